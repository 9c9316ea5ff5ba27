"""Writing files so that nothing is lost: a temporary name beside the target, moved into place when complete.

Every file the product writes (studies, figures, animations, benchmark results) goes through
:func:`atomic_path`: the new content is written to ``.<name>.tmp-<random>`` in the target's
directory and moved over the target with :func:`os.replace` only once it is complete.  An
exception, a Ctrl-C or a file-size limit (``ulimit -f``: CPython ignores SIGXFSZ, so the write
fails with EFBIG) leaves the old file as it was and removes the temporary one.  A directory
(a zarr store) is swapped: the old one is renamed aside, the new one renamed in, the old one
removed (and put back if the swap fails).

:func:`check_writable` checks, before any work, that the target can be written at all, so that a
long computation is not lost to a bad output path.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import stat
import threading
from collections.abc import Iterator
from typing import TYPE_CHECKING

from pendulum.errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["atomic_path", "check_writable", "deferred_interrupts", "is_temporary", "save_figure", "write_text"]

#: Marker in the names of the temporary files and directories (``.<name>.tmp-<hex>``).
TEMP_MARK = ".tmp-"


def _split(target: str | os.PathLike) -> tuple[str, str, str]:
    """``(path, folder, name)`` of a target (trailing slashes dropped: ``x.zarr/`` is ``x.zarr``)."""
    path = os.fspath(target)
    stripped = path.rstrip("/") or path
    return path, os.path.dirname(stripped) or ".", os.path.basename(stripped)


def is_temporary(name: str) -> bool:
    """Whether a file name is one of :func:`atomic_path`'s temporary names.

    Examples
    --------
    >>> is_temporary(".basin.nc.tmp-1a2b3c4d"), is_temporary("basin.nc")
    (True, False)
    """
    base = os.path.basename(name)
    return base.startswith(".") and TEMP_MARK in base


def check_writable(path: str | os.PathLike, option: str = "", *, directory: bool = False) -> str:
    """Check, before any work is done, that ``path`` can be written; return it as a string.

    The directory must exist and accept a new file (a probe is created and removed there, which
    catches ``/sys``, read-only mounts and permissions), and the target must not be an existing
    directory when a file is wanted, nor an existing file when a directory (a zarr store) is.

    Parameters
    ----------
    path : str or os.PathLike
        The file (or directory, with ``directory=True``) to be written.
    option : str
        The command-line option that named it (``"--save"``), for the message; ``""`` for none.
    directory : bool
        Whether the target is a directory (a zarr store) rather than a file.

    Returns
    -------
    str

    Raises
    ------
    pendulum.errors.InputError
        One line, starting with ``option:``, saying what is wrong.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> check_writable(os.path.join(folder, "fig.png"), "--output") == os.path.join(folder, "fig.png")
    True
    >>> check_writable(folder, "--output")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --output: '...' is a directory; give a file name, e.g. .../figure.png
    >>> check_writable("/sys/x.nc", "--save")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --save: cannot write '/sys/x.nc': Permission denied
    """
    prefix = f"{option}: " if option else ""
    path, folder, name = _split(path)
    if not name.strip():
        raise InputError(f"{prefix}give a file name, e.g. {'study.zarr' if directory else 'figure.png'}")
    if not directory and os.path.isdir(path):
        extension = os.path.splitext(name)[1].lower()
        example = os.path.join(path, ("study" if extension in (".nc", ".zarr") else "figure") + (extension or ".png"))
        raise InputError(f"{prefix}{path!r} is a directory; give a file name, e.g. {example}")
    if directory and os.path.lexists(path) and not os.path.isdir(path):
        raise InputError(f"{prefix}{path!r} is a file, not a directory store; remove it or give another name")
    if not os.path.isdir(folder):
        raise InputError(f"{prefix}the directory {folder!r} does not exist")
    probe = os.path.join(folder, f".{name}.probe-{secrets.token_hex(4)}")
    try:
        with deferred_interrupts():  # a Ctrl-C between the two calls left the probe behind
            os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            os.unlink(probe)
    except OSError as error:
        raise InputError(f"{prefix}cannot write {path!r}: {error.strerror or error}") from None
    return path


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Hold back Ctrl-C (SIGINT) until the block ends, then raise the KeyboardInterrupt.

    For writers that must not be stopped half-way: an h5py write interrupted inside its file
    driver, or a swap of two directories.  Outside the main thread, or when SIGINT is not
    handled by Python, the block runs as it is.

    Examples
    --------
    A Ctrl-C half-way through the block (here raised by the block itself) waits for its end:

    >>> previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # Python's own, as in a script
    >>> try:
    ...     with deferred_interrupts():
    ...         signal.raise_signal(signal.SIGINT)
    ...         print("the block runs to its end")
    ... except KeyboardInterrupt:
    ...     print("then KeyboardInterrupt")
    ... finally:
    ...     _ = signal.signal(signal.SIGINT, previous)
    the block runs to its end
    then KeyboardInterrupt
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):  # SIG_IGN, SIG_DFL or None: nothing of Python's to defer
        yield
        return
    received: list[object] = []
    signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt


def _mode_of(path: str) -> int | None:
    """Permissions of the file or directory at ``path``, or None if there is none."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return None


def _remove(path: str) -> None:
    with contextlib.suppress(OSError):
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.unlink(path)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, *, directory: bool = False) -> Iterator[str]:
    """Yield a temporary path beside ``target``; move it over ``target`` when the block completes.

    The temporary file (or empty directory, with ``directory=True``) is created in the target's
    directory as ``.<name>.tmp-<hex>``, so the final move is a rename within one file system.  If
    the block raises anything (KeyboardInterrupt included), the temporary path is removed and
    ``target`` is left as it was.

    Parameters
    ----------
    target : str or os.PathLike
        The file or directory to write.
    directory : bool
        Whether the target is a directory (a zarr store): the new one is swapped in for the old.

    Yields
    ------
    str
        The temporary path to write to (an empty file, or an empty directory).

    Raises
    ------
    OSError
        If the temporary path cannot be created or moved into place (the target is left as it was).

    Examples
    --------
    >>> import tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "notes.txt")
    >>> with atomic_path(path) as temporary:
    ...     with open(temporary, "w") as file:
    ...         _ = file.write("complete")
    >>> from pathlib import Path
    >>> Path(path).read_text(), os.listdir(os.path.dirname(path))
    ('complete', ['notes.txt'])
    >>> with atomic_path(path) as temporary:
    ...     with open(temporary, "w") as file:
    ...         _ = file.write("half")
    ...     raise RuntimeError("failed half-way")
    Traceback (most recent call last):
    ...
    RuntimeError: failed half-way
    >>> Path(path).read_text(), os.listdir(os.path.dirname(path))
    ('complete', ['notes.txt'])
    """
    _, folder, name = _split(target)
    final = os.path.join(folder, name)
    mode = _mode_of(final)  # a replaced file keeps its permissions; a new one gets the umask's
    while True:
        temporary = os.path.join(folder, f".{name}{TEMP_MARK}{secrets.token_hex(4)}")
        try:
            if directory:
                os.mkdir(temporary, 0o777)
            else:
                os.close(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:
            continue
    try:
        yield temporary
        with deferred_interrupts():
            if mode is not None:
                os.chmod(temporary, mode)
            if directory:
                _swap_directory(temporary, final)
            else:
                os.replace(temporary, final)
    except BaseException:
        _remove(temporary)
        raise


def _swap_directory(new: str, target: str) -> None:
    """Put the directory ``new`` at ``target``: the old one aside, the new one in, the old one removed."""
    folder, name = os.path.split(target)
    if not os.path.lexists(target):
        os.rename(new, target)
        return
    old = os.path.join(folder or ".", f".{name}.old-{secrets.token_hex(4)}")
    os.rename(target, old)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(old, target)
        raise
    _remove(old)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically: the old file stays whole until the new one is.

    Examples
    --------
    >>> import tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "results.json")
    >>> write_text(path, "{}\\n")
    >>> from pathlib import Path
    >>> Path(path).read_text()
    '{}\\n'
    """
    with atomic_path(path) as temporary, open(temporary, "w", encoding="utf-8") as file:
        file.write(text)


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: float, option: str = "") -> str:
    """Save a matplotlib figure to ``path`` atomically, in the format of its extension.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or os.PathLike
        The file to write; its extension (``.png``, ``.pdf``, ``.svg``, ...) gives the format.
    dpi : float
        Resolution.
    option : str
        The command-line option that named the file, for the message (``"--output"``).

    Returns
    -------
    str
        The path written.

    Raises
    ------
    pendulum.errors.InputError
        One line naming ``option`` if the file cannot be written (the old file is left as it was).

    Examples
    --------
    >>> import tempfile
    >>> from pendulum._figure import agg_figure
    >>> path = save_figure(agg_figure((2.0, 1.0)), os.path.join(tempfile.mkdtemp(), "f.png"), dpi=50)
    >>> from pathlib import Path
    >>> Path(path).read_bytes()[:4]
    b'\\x89PNG'
    """
    path = os.fspath(path)
    extension = os.path.splitext(path.rstrip("/"))[1].lstrip(".").lower()
    prefix = f"{option}: " if option else ""
    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=dpi, format=extension or None)
    except OSError as error:
        raise InputError(f"{prefix}cannot write {path!r}: {error.strerror or error}") from None
    return path
