"""A content-addressed disk cache of compiled CasADi C code, verified before it is loaded.

:func:`load_function` turns C source emitted by ``casadi.CodeGenerator``
into a ``casadi.Function``: it compiles the source once into a shared
library in :func:`cache_dir`, named by a hash of everything that determines
the library, and loads it with ``casadi.external``.  :func:`compiled_library`
does the same for any C source compiled with extra flags, and returns the
path of the verified library (for ``ctypes``).

A damaged library must never reach ``casadi.external``: ``dlopen`` maps the
file, and a library truncated on disk kills the interpreter with SIGBUS when
a page past its end is touched.  So every entry carries a checksum written
when it was built, and a library is loaded only if its size and SHA-256
match.  Each entry of the cache directory is three files::

    <name>_<key>.so        the shared library
    <name>_<key>.so.json   {"size": ..., "sha256": ...} of the library, written after it
    <name>_<key>.so.lock   empty; serialises rebuilds of this entry across processes

A bad entry (damaged, missing its checksum, or refused by ``casadi.external``,
respectively by the dynamic loader for :func:`compiled_library`) is rebuilt
with one ``RuntimeWarning``.  If the cache directory cannot be written,
compiled code goes to a private temporary directory, removed at exit, with
one ``RuntimeWarning``.

Concurrency: files are published with ``os.replace`` (atomic), so no process
sees half a file.  A reader checks an entry without a lock; only if the check
fails does it take the entry's lock (``flock``) and check again, so an entry
that another process published while this one waited is used, not deleted.
Rebuilds happen under the lock, hence a library is compiled once however
many processes ask for it at the same time.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from functools import lru_cache
from pathlib import Path

import casadi as ca

from pendulum.errors import InputError, InputTypeError, PendulumError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no cross-process lock; publication stays atomic
    fcntl = None

__all__ = [
    "CFLAGS",
    "CompilerError",
    "cache_dir",
    "compiled_library",
    "find_compiler",
    "library_path",
    "load_function",
    "set_compile_notes",
]

#: Flags the generated C is compiled with.  No ``-march=native`` (a cached
#: library must run on any machine sharing the cache directory) and no
#: ``-ffast-math`` (non-finite values must propagate so that divergent runs
#: are detected).
CFLAGS: tuple[str, ...] = ("-O3", "-fPIC", "-shared")

# Configured cache directory -> private temporary directory used instead, for
# the life of the process, once the configured one turned out unwritable.
_FALLBACK: dict[Path, Path] = {}
_FALLBACK_LOCK = threading.Lock()


class CompilerError(PendulumError):
    """The C compiler failed, or the library it built cannot be loaded.

    The message is one line; the compiler's full output is kept in ``output``.

    Parameters
    ----------
    message : str
        What failed, on one line.
    output : str, optional
        The compiler's full output (stderr then stdout), if any.

    Examples
    --------
    >>> error = CompilerError("gcc failed to compile f.c", output="f.c:1:1: error: ...")
    >>> str(error), error.output
    ('gcc failed to compile f.c', 'f.c:1:1: error: ...')
    """

    def __init__(self, message: str, output: str = "") -> None:
        super().__init__(message)
        self.output = output


class _Missing(Exception):
    """The entry has no library file (yet)."""


class _Unusable(Exception):
    """The entry exists but must not or cannot be loaded; the message says why."""


def find_compiler() -> str | None:
    """The C compiler used for generated code: ``gcc``, else ``cc``, else None.

    Returns
    -------
    str or None
        Absolute path of the compiler, or None if neither is on ``PATH``.

    Examples
    --------
    >>> import subprocess
    >>> subprocess.run([find_compiler(), "--version"], capture_output=True).returncode  # it runs
    0
    """
    return shutil.which("gcc") or shutil.which("cc")


def cache_dir() -> Path:
    """Where compiled libraries are kept.

    ``$PENDULUM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/pendulum``, else
    ``~/.cache/pendulum``.  Libraries are named by a hash of their source,
    compiler and flags, so the directory can be shared and deleted at any time.

    Returns
    -------
    pathlib.Path
        The configured directory (it need not exist yet).

    Examples
    --------
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {"PENDULUM_CACHE_DIR": "/scratch/pendulum-cache"}):
    ...     str(cache_dir())
    '/scratch/pendulum-cache'
    >>> with mock.patch.dict(os.environ, {"PENDULUM_CACHE_DIR": "", "XDG_CACHE_HOME": "/var/cache/me"}):
    ...     str(cache_dir())  # an empty PENDULUM_CACHE_DIR counts as unset
    '/var/cache/me/pendulum'
    """
    if os.environ.get("PENDULUM_CACHE_DIR"):
        return Path(os.environ["PENDULUM_CACHE_DIR"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "pendulum"


def library_path(name: str, source: str, compiler: str, flags: Sequence[str] = ()) -> Path:
    """Path of the cached shared library for ``source`` compiled by ``compiler``.

    The file name is ``name`` and the first 16 hex digits of the SHA-256 of
    the source, the compiler, :data:`CFLAGS`, the extra ``flags`` and the
    CasADi version.  It lies in :func:`cache_dir`, or in this process's
    private temporary directory if the cache directory turned out unwritable.

    Parameters
    ----------
    name : str
        Name of the generated C function (a C identifier).
    source : str
        The C source, as returned by ``casadi.CodeGenerator.dump()``.
    compiler : str
        Path of the C compiler.
    flags : sequence of str
        Compiler options added after :data:`CFLAGS` (default none).

    Returns
    -------
    pathlib.Path
        Where the library is (or will be) cached.

    Raises
    ------
    ValueError
        If ``name`` is not a C identifier or ``flags`` is not a sequence of options.

    Examples
    --------
    >>> path = library_path("sq", "/* C source */", "gcc")
    >>> path.name.startswith("sq_"), path.suffix, len(path.stem)
    (True, '.so', 19)
    >>> path == library_path("sq", "/* other C source */", "gcc")
    False
    >>> path == library_path("sq", "/* C source */", "gcc", flags=("-fopenmp",))
    False
    """
    _check_name(name)
    flags = _check_flags(flags)
    digest = hashlib.sha256("\0".join([source, compiler, *CFLAGS, *flags, ca.__version__]).encode()).hexdigest()
    return _directory(cache_dir()) / f"{name}_{digest[:16]}.so"


def compiled_library(name: str, source: str, compiler: str, flags: Sequence[str] = ()) -> Path:
    """The shared library of any C ``source``, compiled (once) with extra ``flags``, verified, and its path.

    The same content-addressed, verified cache as :func:`load_function`
    (named by :func:`library_path`, checked against its size and SHA-256,
    rebuilt under a lock when damaged), for C that is called through
    ``ctypes`` instead of ``casadi.external``.  The build is
    ``compiler CFLAGS flags source.c -o library -lm``; an entry that the
    dynamic loader refuses is rebuilt like a damaged one.  A verified path is
    remembered for the life of the process.

    Parameters
    ----------
    name : str
        Name of the library (a C identifier; the file name starts with it).
    source : str
        The whole C translation unit.
    compiler : str
        Path of the C compiler (see :func:`find_compiler`).
    flags : sequence of str
        Compiler options added after :data:`CFLAGS`, e.g. ``("-fopenmp",)``;
        part of the library's name.

    Returns
    -------
    pathlib.Path
        The library, whole and loadable (``ctypes.CDLL(path)``).

    Raises
    ------
    CompilerError
        If the compiler cannot be run or fails (for instance on an option it
        does not know), if the library it built cannot be loaded, or if no
        directory at all can be written.
    ValueError
        If ``name`` is not a C identifier or ``flags`` is not a sequence of options.

    Warns
    -----
    RuntimeWarning
        As :func:`load_function`.

    Examples
    --------
    >>> import ctypes
    >>> source = "double twice(double x) { return 2 * x; }"
    >>> path = compiled_library("twice", source, find_compiler(), flags=("-fno-math-errno",))
    >>> twice = ctypes.CDLL(str(path)).twice
    >>> twice.restype, twice.argtypes = ctypes.c_double, [ctypes.c_double]
    >>> twice(1.5)
    3.0
    """
    return _cached(name, source, compiler, _check_flags(flags), _checked_library, "it")


def load_function(name: str, source: str, compiler: str) -> ca.Function:
    """The function ``name`` of generated C ``source``, compiled (once) and loaded.

    The library is looked up in the cache (see :func:`library_path`); it is
    loaded only if its size and SHA-256 match those recorded when it was
    built.  Otherwise it is compiled, which takes from a fraction of a second
    to a few seconds.  A loaded Function is kept for the life of the process.

    Parameters
    ----------
    name : str
        Name of the Function in the generated code (a C identifier).
    source : str
        The C source, as returned by ``casadi.CodeGenerator.dump()``.
    compiler : str
        Path of the C compiler (see :func:`find_compiler`).

    Returns
    -------
    casadi.Function
        The compiled Function, with the inputs and outputs it was generated with.

    Raises
    ------
    CompilerError
        If the compiler cannot be run or fails, if the library it built
        cannot be loaded, or if no directory at all can be written.
    ValueError
        If ``name`` is not a C identifier.

    Warns
    -----
    RuntimeWarning
        Once, if a cached library is damaged or cannot be loaded (it is
        rebuilt); once per process, if the cache directory cannot be written
        (a temporary directory is used instead).

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> generator = ca.CodeGenerator("sq.c", {"with_header": False})
    >>> generator.add(ca.Function("sq", [x], [x**2]))
    >>> sq = load_function("sq", generator.dump(), find_compiler())
    >>> float(sq(3.0))
    9.0
    """
    return _cached(name, source, compiler, (), lambda path: _load(path, name), f"function {name!r}")


def _cached(name: str, source: str, compiler: str, flags: tuple[str, ...], opener: Callable[[str], object], what: str):
    """``opener(path)`` of the verified cache entry, built first if missing or bad (the core of both loaders).

    ``opener`` verifies and loads the library at a path, raising _Missing or _Unusable; ``what`` names what it
    loads, for the error raised when a fresh build cannot be loaded.
    """
    configured = cache_dir()
    path = library_path(name, source, compiler, flags)
    try:
        return opener(str(path))  # fast path: loaded before, or verified without a lock
    except (_Missing, _Unusable):
        pass
    try:
        return _repair(path, name, source, compiler, flags, opener, what)
    except OSError as error:
        if path.parent != configured:  # already the private directory
            raise CompilerError(f"cannot write compiled code to {path.parent} ({_reason(error)})") from None
        fallback = _fall_back(configured, error)
    path = fallback / path.name
    try:
        return _repair(path, name, source, compiler, flags, opener, what)
    except OSError as error:
        raise CompilerError(
            f"cannot write compiled code to {configured} nor to {fallback} ({_reason(error)}); "
            "set PENDULUM_CACHE_DIR to a writable directory"
        ) from None


def _check_name(name: str) -> None:
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        raise InputError(f"name must be the C identifier of the generated function, got {name!r}")


def _check_flags(flags) -> tuple[str, ...]:
    if isinstance(flags, (str, bytes)) or not isinstance(flags, Sequence):
        raise InputError(f"flags must be a sequence of compiler options such as ('-fopenmp',), got {flags!r}")
    for flag in flags:
        if not (isinstance(flag, str) and flag.startswith("-") and "\0" not in flag):
            raise InputError(f"flags must be compiler options starting with '-', got {flag!r}")
    return tuple(flags)


def _directory(configured: Path) -> Path:
    return _FALLBACK.get(configured, configured)


def _sidecar(path: Path) -> Path:
    return path.with_name(path.name + ".json")


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


@lru_cache(maxsize=128)  # bounded: sweeps over configurations must not grow memory without end
def _load(path: str, name: str) -> ca.Function:
    """Verify the library at ``path`` against its checksum, then load it (raises _Missing or _Unusable)."""
    _verify(Path(path))
    try:
        return ca.external(name, path)
    except RuntimeError as error:
        raise _Unusable(f"casadi.external cannot load it ({_casadi_reason(str(error), path)})") from None


@lru_cache(maxsize=128)  # bounded: sweeps over configurations must not grow memory without end
def _checked_library(path: str) -> Path:
    """Verify the library at ``path`` and that the dynamic loader takes it (raises _Missing or _Unusable)."""
    _verify(Path(path))
    try:
        ctypes.CDLL(path)
    except OSError as error:
        raise _Unusable(f"the dynamic loader cannot load it ({str(error).strip()[:300]})") from None
    return Path(path)


def _verify(path: Path) -> None:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _Missing(str(path)) from None
    except OSError as error:
        raise _Unusable(f"it cannot be read ({_reason(error)})") from None
    try:
        record = json.loads(_sidecar(path).read_text())
        size, digest = int(record["size"]), str(record["sha256"])
    except FileNotFoundError:
        raise _Unusable(f"its checksum file {_sidecar(path).name} is missing") from None
    except (OSError, ValueError, KeyError, TypeError):
        raise _Unusable(f"its checksum file {_sidecar(path).name} is unreadable") from None
    if len(data) != size:
        raise _Unusable(f"it has {len(data)} bytes where {size} were written")
    if hashlib.sha256(data).hexdigest() != digest:
        raise _Unusable("its SHA-256 differs from the one recorded when it was written")


def _casadi_reason(message: str, path: str) -> str:
    """The informative line of CasADi's multi-line error: the loader's reason, else the last line."""
    found = re.search(rf"Error code: {re.escape(path)}: (.+)", message)
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    return (found.group(1).strip() if found else lines[-1] if lines else "no reason given")[:300]


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Hold the entry's lock file (creating the directory); OSError if it cannot be written."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(f"{path}.lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _repair(
    path: Path,
    name: str,
    source: str,
    compiler: str,
    flags: tuple[str, ...],
    opener: Callable[[str], object],
    what: str,
):
    """Slow path, under the entry's lock: check again, rebuild a missing or bad entry, open it."""
    with _locked(path):
        try:
            return opener(str(path))  # another process may have published it while we waited
        except _Missing:
            pass
        except _Unusable as bad:
            # Under the lock no other process publishes this entry, so what is deleted is what was found bad.
            warnings.warn(
                f"pendulum: the cached library {path} is unusable ({bad}); rebuilding it", RuntimeWarning, stacklevel=3
            )
            path.unlink(missing_ok=True)
            _sidecar(path).unlink(missing_ok=True)
        _build(path, name, source, compiler, flags)
        try:
            return opener(str(path))
        except (_Missing, _Unusable) as bad:
            raise CompilerError(f"{compiler} built {path}, but {what} cannot be loaded: {bad}") from None


#: Whether a compile says so on stderr (a terminal only); see :func:`set_compile_notes`.
_COMPILE_NOTES = [True]


def set_compile_notes(enabled: bool) -> bool:
    """Say, or not, on stderr when a new law is compiled (once per law; the library is then cached).

    The note appears only where stderr is a terminal and the compile takes more than half a second,
    with the time it took (a new law takes ~1-10 s, a cached one nothing); the command line's
    ``--quiet`` turns it off.

    Parameters
    ----------
    enabled : bool
        True to print the note (the default), False for silence.

    Returns
    -------
    bool
        The setting before, to restore it.

    Examples
    --------
    >>> before = set_compile_notes(False)
    >>> set_compile_notes(before)
    False
    """
    if not isinstance(enabled, bool):
        raise InputTypeError(f"enabled must be True or False, got {type(enabled).__name__}")
    before, _COMPILE_NOTES[0] = _COMPILE_NOTES[0], enabled
    return before


def _build(path: Path, name: str, source: str, compiler: str, flags: tuple[str, ...] = ()) -> None:
    """Compile ``source`` into ``path`` and record its checksum (the caller holds the entry's lock)."""
    if not (_COMPILE_NOTES[0] and sys.stderr is not None and sys.stderr.isatty()):
        _compile(path, name, source, compiler, flags)
        return
    # The first run of a new law waits for the compiler (a second, up to ~10 s): say why, once, if it takes
    # more than half a second (the small probes finish before that and say nothing).
    lock, state, start = threading.Lock(), {"done": False, "said": False}, time.perf_counter()

    def announce() -> None:
        with lock:
            if not state["done"]:
                print(f"pendulum: compiling {name} (once: cached in {path.parent}) ...", end="", file=sys.stderr,
                      flush=True)  # fmt: skip
                state["said"] = True

    timer = threading.Timer(0.5, announce)
    timer.daemon = True
    timer.start()
    try:
        _compile(path, name, source, compiler, flags)
    finally:
        timer.cancel()
        with lock:
            state["done"] = True
            if state["said"]:
                print(f" {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)


def _compile(path: Path, name: str, source: str, compiler: str, flags: tuple[str, ...]) -> None:
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".build-") as build:
        c_file, library, record = Path(build) / f"{name}.c", Path(build) / path.name, Path(build) / "record.json"
        c_file.write_text(source)
        try:
            result = subprocess.run(
                [compiler, *CFLAGS, *flags, str(c_file), "-o", str(library), "-lm"], capture_output=True, text=True
            )
        except OSError as error:
            raise CompilerError(f"cannot run the C compiler {compiler!r} ({_reason(error)})") from None
        if result.returncode != 0 or not library.is_file():
            output = "\n".join(part.strip() for part in (result.stderr, result.stdout) if part.strip())
            raise CompilerError(_failure(compiler, c_file, result.returncode, output), output)
        data = library.read_bytes()
        record.write_text(json.dumps({"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}))
        os.replace(library, path)  # atomic: no process sees half a library
        os.replace(record, _sidecar(path))  # last: a checksum only ever describes a whole library


def _failure(compiler: str, c_file: Path, returncode: int, output: str) -> str:
    """One line: the compiler, the file, and the first error it reported."""
    lines = [line.replace(f"{c_file.parent}{os.sep}", "").strip() for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if re.search(r"\berror\b", line, re.IGNORECASE)]
    detail = (errors or lines or ["no output"])[0][:300]
    return f"{compiler} failed to compile {c_file.name} (exit status {returncode}): {detail}"


def _fall_back(configured: Path, error: OSError) -> Path:
    """The private temporary directory that replaces ``configured`` for this process (warns once)."""
    with _FALLBACK_LOCK:
        if configured not in _FALLBACK:
            try:
                private = Path(tempfile.mkdtemp(prefix="pendulum-cache-"))
            except OSError as second:
                raise CompilerError(
                    f"cannot write compiled code to {configured} ({_reason(error)}) nor create a "
                    f"temporary directory ({_reason(second)}); "
                    "set PENDULUM_CACHE_DIR to a writable directory"
                ) from None
            atexit.register(shutil.rmtree, private, ignore_errors=True)
            _FALLBACK[configured] = private
            warnings.warn(
                f"pendulum: cannot write to the cache directory {configured} ({_reason(error)}); "
                f"compiled code goes to {private} for this process only; "
                "set PENDULUM_CACHE_DIR to a writable directory to keep it",
                RuntimeWarning,
                stacklevel=3,
            )
        return _FALLBACK[configured]
