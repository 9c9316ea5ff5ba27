"""Saving and reloading study Datasets: netCDF (``.nc``, h5netcdf engine) or zarr (``.zarr``), by extension."""

from __future__ import annotations

import io
import json
import os

import numpy as np

from pendulum._files import atomic_path, check_writable, deferred_interrupts
from pendulum.errors import InputError
from pendulum.studies._registry import study_variables
from pendulum.studies._runs import STATUS_DTYPE

__all__ = ["FORMATS", "check_study_path", "load", "save"]

#: File extensions :func:`save` and :func:`load` understand, and their formats.
FORMATS = {".nc": "netCDF4 (h5netcdf)", ".zarr": "zarr"}


def check_study_path(path: str | os.PathLike, *, must_exist: bool = False, option: str = "") -> str:
    """``path`` as a string if its extension is one of :data:`FORMATS` and it can be read (or written), else InputError.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.nc`` file or ``.zarr`` store.
    must_exist : bool
        Require that it exists (for reading); otherwise require that it can be written: its directory
        exists and accepts a new file, and it is not a directory (``.nc``) or a file (``.zarr``).
    option : str
        The command-line option that named it (``"--save"``), to start the message with; ``""`` for none.

    Returns
    -------
    str

    Raises
    ------
    InputError
        For another extension, a missing file (``must_exist``), or a path that cannot be written.

    Examples
    --------
    >>> check_study_path("basin.nc")
    'basin.nc'
    >>> check_study_path("basin.csv")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: cannot tell the format of 'basin.csv': the extension must be .nc (netCDF) or ...
    >>> check_study_path("/sys/basin.nc", option="--save")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --save: cannot write '/sys/basin.nc': Permission denied
    """
    path = os.fspath(path)
    prefix = f"{option}: " if option else ""
    extension = os.path.splitext(path.rstrip("/"))[1].lower()
    if extension not in FORMATS:
        raise InputError(
            f"{prefix}cannot tell the format of {path!r}: the extension must be .nc (netCDF) or .zarr (zarr)"
        )
    if must_exist:
        if not os.path.exists(path):
            raise InputError(f"{prefix}no such study file: {path!r}")
        return path
    folder = os.path.dirname(path.rstrip("/")) or "."
    if not os.path.isdir(folder):
        raise InputError(f"{prefix}cannot write {path!r}: the directory {folder!r} does not exist")
    return check_writable(path, option, directory=extension == ".zarr")


def _check_attrs(dataset) -> None:
    """InputError naming an attribute netCDF cannot hold (None, bool, dict, ...)."""
    for owner, attrs in [("dataset", dataset.attrs)] + [(name, v.attrs) for name, v in dataset.variables.items()]:
        for key, value in attrs.items():
            ok = isinstance(value, (str, int, float, np.integer, np.floating, np.ndarray)) and not isinstance(
                value, (bool, np.bool_)
            )
            if not ok:
                raise InputError(
                    f"attribute {key!r} of {owner} is a {type(value).__name__}, which netCDF cannot store; "
                    "use a string (JSON), a number or an array"
                )


def save(dataset, path: str | os.PathLike) -> str:
    """Write a study Dataset to ``path``: netCDF for ``.nc``, zarr for ``.zarr`` (replaced if it exists).

    The Dataset is written to a temporary name beside ``path`` and moved into place only when it is
    complete, so a failed or interrupted save (an exception, Ctrl-C, a full disk or ``ulimit -f``)
    leaves the old file as it was and no partial one.  The completeness mark :data:`COMPLETE_ATTR`
    (the variables and their shapes, as JSON) is written last; :func:`load` requires it.  Ctrl-C
    during the write itself is held back until the write ends (an h5py write stopped half-way
    crashes the interpreter), then raised.

    Parameters
    ----------
    dataset : xarray.Dataset
        A study result (attrs must be strings, numbers or arrays).
    path : str or os.PathLike
        The file (``.nc``) or directory store (``.zarr``).

    Returns
    -------
    str
        The path written.

    Raises
    ------
    InputError
        For an unknown extension, a path that cannot be written (the message names the reason, e.g.
        ``File too large``), or an attribute netCDF cannot hold.

    Examples
    --------
    >>> import os, tempfile, xarray as xr
    >>> ds = xr.Dataset({"status": ("run", ["converged", "diverged"])}, attrs={"study": "demo"})
    >>> path = save(ds, os.path.join(tempfile.mkdtemp(), "demo.nc"))
    >>> load(path).status.values.tolist()
    ['converged', 'diverged']
    """
    path = check_study_path(path)
    _check_attrs(dataset)
    mark = json.dumps(
        {
            "variables": {str(name): list(v.shape) for name, v in dataset.variables.items()},
            "array_attrs": sorted(k for k, v in dataset.attrs.items() if isinstance(v, np.ndarray) and v.ndim),
        }
    )
    netcdf = path.rstrip("/").lower().endswith(".nc")
    try:
        with atomic_path(path, directory=not netcdf) as temporary, deferred_interrupts():
            (_write_netcdf if netcdf else _write_zarr)(dataset, temporary, mark)
    except OSError as error:
        raise InputError(f"cannot write {path!r}: {error.strerror or error}") from None
    return path


#: The attribute :func:`save` writes last and :func:`load` requires: JSON of the variables' shapes.
COMPLETE_ATTR = "pendulum_saved"


class _FailSafeFile(io.RawIOBase):
    """A file for h5py that never reports a failed write: the first OSError is kept, the rest goes to memory.

    h5py crashes the interpreter (a segfault at exit) after a write fails inside its file driver, as
    with ``ulimit -f`` (EFBIG) or a full disk (ENOSPC).  So the writer finishes in memory, and
    :func:`save` raises the kept error afterwards (the temporary file is then removed).
    """

    def __init__(self, raw) -> None:
        super().__init__()
        self.raw, self.memory, self.error = raw, None, None

    def readable(self) -> bool:
        return True

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def _target(self):
        return self.raw if self.memory is None else self.memory

    def _fail(self, error: OSError, position: int) -> None:
        self.error = error
        self.raw.seek(0)
        self.memory = io.BytesIO(self.raw.read())
        self.memory.seek(position)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._target().seek(offset, whence)

    def tell(self) -> int:
        return self._target().tell()

    def readinto(self, buffer) -> int:
        return self._target().readinto(buffer)

    def write(self, data) -> int:
        if self.memory is None:
            view, start, done = memoryview(data).cast("B"), self.raw.tell(), 0
            try:
                while done < len(view):
                    done += self.raw.write(view[done:])
                return done
            except OSError as error:
                self._fail(error, start)
        return self.memory.write(data)

    def truncate(self, size: int | None = None) -> int:
        if self.memory is None:
            try:
                return self.raw.truncate(size)
            except OSError as error:
                self._fail(error, self.raw.tell())
        return self.memory.truncate(size)

    def flush(self) -> None:
        pass


def _write_netcdf(dataset, path: str, mark: str) -> None:
    import h5netcdf

    with open(path, "r+b", buffering=0) as raw:
        file = _FailSafeFile(raw)
        dataset.to_netcdf(file, engine="h5netcdf")
        if file.error is None:
            with h5netcdf.File(file, "a") as appended:  # the mark last, once everything else is written
                appended.attrs[COMPLETE_ATTR] = mark
        if file.error is not None:
            raise file.error


def _write_zarr(dataset, path: str, mark: str) -> None:
    import zarr

    # zarr v3 specifies variable-length strings, not fixed-width unicode: write status as objects.  Every
    # chunk is written, even one equal to the fill value, so that load can tell a deleted chunk.
    strings = [name for name, v in dataset.variables.items() if v.dtype.kind == "U"]
    dataset.assign({name: dataset[name].astype(object) for name in strings}).to_zarr(
        path, mode="w", consolidated=False, write_empty_chunks=True
    )
    zarr.open_group(path, mode="r+").attrs[COMPLETE_ATTR] = mark


def load(path: str | os.PathLike):
    """Read a study Dataset written by :func:`save`, into memory, identical to what was saved, after checking it.

    The file must be whole: it opens as netCDF (or zarr), holds the completeness mark that
    :func:`save` writes last, every variable it lists with its shape, and (for a study it knows,
    ``attrs["study"]``) every variable of that study over its coordinates; a zarr store must hold
    every chunk.  String variables come back as fixed-width unicode, as the studies make them, and
    array attributes as arrays (zarr keeps them as JSON lists), so a loaded study saves again in
    either format.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.nc`` file or ``.zarr`` store.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    InputError
        One line naming the file, for an unknown extension, a path that does not exist, or a file
        that is not whole (truncated, empty, not netCDF/zarr, a missing variable, mark or chunk).

    Examples
    --------
    See :func:`save`.
    """
    path = check_study_path(path, must_exist=True)
    if path.rstrip("/").lower().endswith(".nc"):
        dataset = _read_netcdf(path)
    else:
        dataset = _read_zarr(path)
    mark = dataset.attrs.pop(COMPLETE_ATTR, None)
    _check_complete(dataset, path, mark)
    for name, variable in dataset.variables.items():
        if variable.dtype.kind in "OUST" and variable.size and isinstance(variable.values.flat[0], (str, bytes)):
            width = max(len(str(v)) for v in variable.values.ravel())
            dtype = STATUS_DTYPE if name.endswith("status") and width <= 10 else f"<U{width}"
            dataset[name] = variable.astype(dtype)
    arrays = set(json.loads(mark).get("array_attrs", ()))
    for key, value in list(dataset.attrs.items()):
        dataset.attrs[key] = _attr(value, as_array=key in arrays)
    return dataset


def _attr(value, *, as_array: bool):
    """An attribute as the study had it: an array where it was one, else a Python number or string.

    zarr gives a list for an array (JSON) and netCDF a scalar for an array of one value.
    """
    if as_array:
        return np.atleast_1d(np.asarray(value))
    if isinstance(value, list):
        return np.asarray(value)
    if (isinstance(value, np.ndarray) and value.ndim == 0) or isinstance(value, np.generic):
        return value.item()
    return value


def _first_line(error: BaseException) -> str:
    text = " ".join(str(error).split()) or type(error).__name__
    return text if len(text) <= 200 else text[:197] + "..."


def _refuse(path: str, problem: str):
    return InputError(f"study file {path!r} {problem}")


def _read_netcdf(path: str):
    import xarray as xr

    if os.path.isdir(path):
        raise _refuse(path, "is a directory, not a netCDF file")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as opened:
            return opened.load()
    except MemoryError:
        raise
    except Exception as error:  # h5py and xarray raise OSError, KeyError, ValueError ... for a damaged file
        raise _refuse(
            path, f"is not a netCDF file that can be read ({_first_line(error)}); it is truncated, empty or not a study"
        ) from None


def _read_zarr(path: str):
    import xarray as xr
    import zarr

    if not os.path.isdir(path):
        raise _refuse(path, "is not a zarr store (a directory)")
    try:
        group = zarr.open_group(path, mode="r")
        arrays = list(group.arrays())
    except MemoryError:
        raise
    except Exception as error:
        raise _refuse(path, f"is not a zarr store that can be read ({_first_line(error)})") from None
    for name, array in arrays:  # a missing chunk would be read as the fill value: refuse it
        if array.nchunks_initialized < array.nchunks:
            raise _refuse(
                path,
                f"is incomplete: variable {name!r} has {array.nchunks_initialized} of its {array.nchunks} chunks "
                "(an interrupted save, or files deleted from the store?)",
            )
    try:
        with xr.open_zarr(path, consolidated=False) as opened:
            return opened.load()
    except MemoryError:
        raise
    except Exception as error:
        raise _refuse(path, f"is not a zarr store that can be read ({_first_line(error)})") from None


def _study_variables(dataset) -> dict[str, tuple[str, ...]]:
    """The variables (and their dims) every Dataset of ``attrs["study"]`` holds (its registry entry says which);
    {} for a study that is not registered."""
    try:
        return study_variables(dataset.attrs)
    except (KeyError, TypeError, ValueError) as error:
        raise InputError(f"attribute {error} is missing or not JSON") from None


def _check_complete(dataset, path: str, mark) -> None:
    """InputError naming ``path`` unless it holds the completeness mark, the variables it lists and its study's."""
    hint = "(an interrupted save?)"
    if not isinstance(mark, str):
        raise _refuse(
            path,
            f"is incomplete: it has no completeness mark {COMPLETE_ATTR!r}, which save writes last "
            "(an interrupted save, or a file written by another program or an older pendulum)",
        )
    try:
        listed = json.loads(mark)["variables"]
    except (ValueError, KeyError, TypeError):
        raise _refuse(path, f"is damaged: its completeness mark {COMPLETE_ATTR!r} is not what save writes") from None
    for name, shape in listed.items():
        if name not in dataset.variables:
            raise _refuse(path, f"is incomplete: no variable {name!r} {hint}")
        if list(dataset.variables[name].shape) != list(shape):
            found = dataset.variables[name].shape
            raise _refuse(path, f"is damaged: variable {name!r} has shape {found}, saved as {tuple(shape)}")
    try:
        expected = _study_variables(dataset)
    except ValueError as error:
        raise _refuse(path, f"is not a whole {dataset.attrs.get('study')} study: {error}") from None
    for name, dims in expected.items():
        if name not in dataset.variables:
            raise _refuse(path, f"is incomplete: no variable {name!r} {hint}")
        if dataset.variables[name].dims != dims:
            raise _refuse(path, f"is damaged: variable {name!r} is over {dataset.variables[name].dims}, not {dims}")
    for dim in {d for dims in expected.values() for d in dims}:
        if dim not in dataset.coords:
            raise _refuse(path, f"is incomplete: no coordinate {dim!r} {hint}")
