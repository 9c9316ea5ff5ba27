"""Saving and reloading study Datasets: netCDF (``.nc``, h5netcdf engine) or zarr (``.zarr``), by extension."""

from __future__ import annotations

import os

import numpy as np

from pendulum.studies._runs import STATUS_DTYPE

__all__ = ["FORMATS", "check_study_path", "load", "save"]

#: File extensions :func:`save` and :func:`load` understand, and their formats.
FORMATS = {".nc": "netCDF4 (h5netcdf)", ".zarr": "zarr"}


def check_study_path(path: str | os.PathLike, *, must_exist: bool = False) -> str:
    """``path`` as a string if its extension is one of :data:`FORMATS` (and it exists, if asked), else ValueError.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.nc`` file or ``.zarr`` store.
    must_exist : bool
        Require that it exists (for reading); otherwise require that its directory exists (for writing).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For another extension, a missing file (``must_exist``) or a missing directory.

    Examples
    --------
    >>> check_study_path("basin.nc")
    'basin.nc'
    >>> check_study_path("basin.csv")
    Traceback (most recent call last):
    ...
    ValueError: cannot tell the format of 'basin.csv': the extension must be .nc (netCDF) or .zarr (zarr)
    """
    path = os.fspath(path)
    extension = os.path.splitext(path.rstrip("/"))[1].lower()
    if extension not in FORMATS:
        raise ValueError(f"cannot tell the format of {path!r}: the extension must be .nc (netCDF) or .zarr (zarr)")
    if must_exist and not os.path.exists(path):
        raise ValueError(f"no such study file: {path!r}")
    folder = os.path.dirname(path.rstrip("/")) or "."
    if not must_exist and not os.path.isdir(folder):
        raise ValueError(f"cannot write {path!r}: the directory {folder!r} does not exist")
    return path


def _check_attrs(dataset) -> None:
    """ValueError naming an attribute netCDF cannot hold (None, bool, dict, ...)."""
    for owner, attrs in [("dataset", dataset.attrs)] + [(name, v.attrs) for name, v in dataset.variables.items()]:
        for key, value in attrs.items():
            ok = isinstance(value, (str, int, float, np.integer, np.floating, np.ndarray)) and not isinstance(
                value, (bool, np.bool_)
            )
            if not ok:
                raise ValueError(
                    f"attribute {key!r} of {owner} is a {type(value).__name__}, which netCDF cannot store; "
                    "use a string (JSON), a number or an array"
                )


def save(dataset, path: str | os.PathLike) -> str:
    """Write a study Dataset to ``path``: netCDF for ``.nc``, zarr for ``.zarr`` (replaced if it exists).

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
    ValueError
        For an unknown extension, a missing directory, or an attribute netCDF cannot hold.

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
    if path.rstrip("/").lower().endswith(".nc"):
        dataset.to_netcdf(path, engine="h5netcdf")
    else:
        # zarr v3 specifies variable-length strings, not fixed-width unicode: write status as objects
        strings = [name for name, v in dataset.variables.items() if v.dtype.kind == "U"]
        dataset.assign({name: dataset[name].astype(object) for name in strings}).to_zarr(
            path, mode="w", consolidated=False
        )
    return path


def load(path: str | os.PathLike):
    """Read a study Dataset written by :func:`save`, into memory, identical to what was saved.

    String variables come back as fixed-width unicode, as the studies make them.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.nc`` file or ``.zarr`` store.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ValueError
        For an unknown extension or a path that does not exist.

    Examples
    --------
    See :func:`save`.
    """
    import xarray as xr

    path = check_study_path(path, must_exist=True)
    if path.rstrip("/").lower().endswith(".nc"):
        with xr.open_dataset(path, engine="h5netcdf") as opened:
            dataset = opened.load()
    else:
        with xr.open_zarr(path, consolidated=False) as opened:
            dataset = opened.load()
    for name, variable in dataset.variables.items():
        if variable.dtype.kind in "OUST" and variable.size and isinstance(variable.values.flat[0], (str, bytes)):
            width = max(len(str(v)) for v in variable.values.ravel())
            dtype = STATUS_DTYPE if name.endswith("status") and width <= 10 else f"<U{width}"
            dataset[name] = variable.astype(dtype)
    for key, value in list(dataset.attrs.items()):
        if isinstance(value, np.ndarray) and value.ndim == 0:
            dataset.attrs[key] = value.item()
    return dataset
