"""Shared fixtures (random parameter sets and states drawn reproducibly), and the suite's compile cache.

The compile cache
-----------------
pendulum compiles its C code into :func:`pendulum.simulation.cache_dir`, by default the user's
``~/.cache/pendulum``.  The suite must not fill that, and must not be cold on every run either (a
new law takes seconds to compile, and the suite compiles dozens).  So, before pendulum is imported,
this file points ``$PENDULUM_CACHE_DIR`` at a directory of the suite's own that persists across runs:
``<system temp dir>/pendulum-test-cache-<uid>``.  Reuse is safe: each library is named by a hash
of its source, compiler, flags and CasADi version, and checked against its recorded size and
SHA-256 before it is loaded.  Delete the directory for a cold run.

Because it is set in ``os.environ`` at import, it reaches the pytest-xdist workers and every
subprocess a test starts.  Tests that need a cache of their own (a cold compile, an unwritable
directory) still set ``PENDULUM_CACHE_DIR`` themselves with ``monkeypatch``.

A ``PENDULUM_CACHE_DIR`` that is already set is kept: it is the documented way to say where compiled
code goes (a CI job that caches a directory between runs, a machine with a small /tmp), and what
the suite puts there is as safe to share as any other cached library.

The directory is created with mode 0700; one that is not a directory of this user, or that others
may write, is not used (a library planted there would be loaded and run): the run then compiles
into a fresh private directory instead.  The header of the run names the directory in use.
"""

import atexit
import getpass
import os
import shutil
import stat
import tempfile

import numpy as np
import pytest


def _suite_cache_dir() -> str:
    """The suite's persistent cache directory, or a fresh private one if that one is not safely ours."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    path = os.path.join(tempfile.gettempdir(), f"pendulum-test-cache-{getpass.getuser() if uid is None else uid}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        info = os.lstat(path)  # not stat: a symbolic link planted in its place is not ours either
        ours = stat.S_ISDIR(info.st_mode) and (uid is None or info.st_uid == uid)
        if ours and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return path
    except OSError:
        pass
    private = tempfile.mkdtemp(prefix="pendulum-test-cache-")
    atexit.register(shutil.rmtree, private, ignore_errors=True)  # by the process that made it (xdist's controller)
    return private


# At import of this file, which pytest loads before it collects any test or doctest module.
_CACHE_SOURCE = "PENDULUM_CACHE_DIR, set before the run" if os.environ.get("PENDULUM_CACHE_DIR") else "the suite's own"
if not os.environ.get("PENDULUM_CACHE_DIR"):
    os.environ["PENDULUM_CACHE_DIR"] = _suite_cache_dir()


def pytest_report_header(config) -> str:
    return f"pendulum compile cache: {os.environ['PENDULUM_CACHE_DIR']} ({_CACHE_SOURCE})"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
