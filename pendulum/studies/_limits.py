"""Actuator and track limits: swing-up from hanging, and a coarse basin, against u_max and x_max.

Each (u_max, x_max) pair is one group of runs sharing the force limit
(``|u| <= u_max``, the saturated law is simulated) and the track
(``|x| <= x_max``, leaving it is failure): the swing-up from ``x0`` (default
the paper's case 1) and a coarse grid over a plane of initial states.  Note
that every distinct ``u_max`` is a distinct closed loop, compiled once (a
second or two) and cached on disk.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum._validate import limit
from pendulum.model import Controller, Params, Unified
from pendulum.simulation import Tolerance
from pendulum.studies._basin import PLANE_RANGES, _shape, check_plane, check_ranges, summary_attrs
from pendulum.studies._robustness import PAPER_START, _x0
from pendulum.studies._runs import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    Group,
    RunSettings,
    add_run_variables,
    check_runs,
    positive,
    run_chunk,
    run_groups,
    settings_attrs,
    state_rows,
    with_limits,
)

__all__ = ["DEFAULT_U_MAX", "DEFAULT_X_MAX", "limits", "smallest_force"]

#: Default force limits of :func:`limits`: 15 values log-spaced from 10 to 500 N.
DEFAULT_U_MAX: tuple[float, ...] = tuple(np.geomspace(10.0, 500.0, 15).tolist())

#: Default track half-lengths of :func:`limits`, m (inf: no track limit).
DEFAULT_X_MAX: tuple[float, ...] = (0.5, 1.0, 2.0, math.inf)


def _limits(values, name: str, unit: str) -> np.ndarray:
    if isinstance(values, (int, float, np.integer, np.floating)) and not isinstance(values, bool):
        values = [values]
    if isinstance(values, str) or not isinstance(values, Sequence | np.ndarray) or len(values) == 0:
        raise ValueError(f"{name} must be a non-empty sequence of limits in {unit}, got {values!r}")
    out = []
    for v in values:
        checked = limit("", name, v, unit=unit, allow_inf=True)
        out.append(math.inf if checked is None else checked)  # None: no limit, as inf
    array = np.asarray(out, dtype=float)
    if np.unique(array).size != array.size:
        raise ValueError(f"{name}: a value is given twice in {array.tolist()!r}")
    return array


def limits(
    u_max: Sequence[float] = DEFAULT_U_MAX,
    x_max: Sequence[float] = DEFAULT_X_MAX,
    *,
    shape: int | Sequence[int] = (21, 21),
    plane: Sequence[str] = ("theta0", "thetadot0"),
    ranges: Mapping[str, Sequence[float]] | None = None,
    x0: Sequence[float] = PAPER_START,
    t_final: float = 30.0,
    params: Params = Params(),
    controller: Controller = Unified(),
    tolerance: Tolerance = Tolerance(),
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    output_dt: float = 0.02,
    chunk_size: int = 1024,
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """Swing-up from ``x0`` and a coarse basin for every force limit ``u_max`` and track half-length ``x_max``.

    Parameters
    ----------
    u_max : sequence of float
        Force limits, N (inf: unsaturated); default :data:`DEFAULT_U_MAX`.
    x_max : sequence of float
        Track half-lengths, m (inf: none); default :data:`DEFAULT_X_MAX`.
    shape : int or (int, int)
        The coarse basin grid over ``plane`` (default 21 x 21).
    plane, ranges
        As for :func:`pendulum.studies.basin` (``x0 = xdot0 = 0`` off the plane).
    x0 : sequence of 4 float
        The swing-up start (default the paper's case 1, :data:`~pendulum.studies.PAPER_START`).
    t_final, params, controller, tolerance, rtol, atol, output_dt, chunk_size, executor, chunk_timeout,
    progress
        As for :func:`pendulum.studies.basin`.

    Returns
    -------
    xarray.Dataset
        Coordinates ``u_max``, ``x_max`` and the plane's two; the per-run
        variables over all four (the basin), the same variables prefixed
        ``hanging_`` over (u_max, x_max) for the swing-up from ``x0``, and
        ``basin_success_rate`` over (u_max, x_max); attrs ``study = "limits"``.

    Raises
    ------
    TypeError, ValueError
        As for :func:`pendulum.studies.basin`; ValueError also for a limit
        that is not positive, or given twice.

    Examples
    --------
    >>> ds = limits([1.0, 1e6], [math.inf], shape=2, t_final=10.0, progress=False)
    >>> ds.hanging_success.sel(x_max=math.inf).values.tolist()
    [False, True]
    """
    u_values = _limits(u_max, "u_max", "N")
    x_values = _limits(x_max, "x_max", "m")
    plane = check_plane(plane)
    shape = _shape(shape, 2)
    check_runs(u_values.size * x_values.size * (math.prod(shape) + 1), "limits")
    ranges = check_ranges(ranges, plane, PLANE_RANGES)
    start = _x0(x0)
    base = RunSettings(
        t_final=t_final, params=params, controller=controller, tolerance=tolerance, rtol=rtol, atol=atol,
        output_dt=output_dt, chunk_size=chunk_size,
    )  # fmt: skip
    axes = {name: np.linspace(*ranges[name], n) for name, n in zip(plane, shape, strict=True)}
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    grid = state_rows(np.zeros(4), {name: g.ravel() for name, g in zip(plane, mesh, strict=True)})
    runs = np.concatenate([start[None, :], grid])
    groups = [Group(with_limits(base, u, x), runs) for u in u_values for x in x_values]
    values = run_groups(groups, executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="limits")
    return _dataset(base, u_values, x_values, axes, values, shape, plane, ranges, start)


def _dataset(base, u_values, x_values, axes, values, shape, plane, ranges, start):
    import xarray as xr

    pairs = (u_values.size, x_values.size)
    per_group = math.prod(shape) + 1
    coords = {"u_max": ("u_max", u_values), "x_max": ("x_max", x_values)}
    coords.update({name: (name, a) for name, a in axes.items()})
    dataset = xr.Dataset(coords=coords)
    reshaped = {key: v.reshape(*pairs, per_group) for key, v in values.items()}
    grid = {k: v[:, :, 1:] for k, v in reshaped.items()}
    add_run_variables(dataset, grid, ("u_max", "x_max", *axes), (*pairs, *shape))
    for key, v in reshaped.items():
        dataset[f"hanging_{key}"] = (("u_max", "x_max"), v[:, :, 0])
        dataset[f"hanging_{key}"].attrs.update(dataset[key].attrs)
        if "long_name" in dataset[key].attrs:
            dataset[f"hanging_{key}"].attrs["long_name"] = f"{dataset[key].attrs['long_name']}, from hanging"
    dataset["basin_success_rate"] = dataset.success.mean(dim=tuple(axes))
    dataset["basin_success_rate"].attrs = {"units": "1", "long_name": "fraction of the coarse basin that succeeds"}
    dataset["u_max"].attrs["units"] = "N"
    dataset["x_max"].attrs["units"] = "m"
    hanging = {key: v[:, :, 0].ravel() for key, v in reshaped.items()}
    dataset.attrs = settings_attrs(
        base, study="limits", **{f"hanging_{k}": v for k, v in summary_attrs(hanging).items()},
        plane=json.dumps(list(plane)), ranges=json.dumps(ranges), grid=json.dumps(list(shape)),
        x0=start, seed="none",
    )  # fmt: skip
    dataset.attrs["u_max"] = u_values
    dataset.attrs["x_max"] = x_values
    return dataset


def smallest_force(
    *,
    low: float = 1.0,
    high: float = 500.0,
    resolution: float = 1.0,
    x0: Sequence[float] = PAPER_START,
    x_max: float | None = None,
    t_final: float = 30.0,
    params: Params = Params(),
    controller: Controller = Unified(),
    tolerance: Tolerance = Tolerance(),
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    output_dt: float = 0.02,
) -> tuple[float, float]:
    """Bisect the force limit at which the swing-up from ``x0`` still succeeds.

    Success need not be monotonic in ``u_max``; the bisection keeps the
    invariant "fails at the lower end, succeeds at the upper end" and so
    returns *a* threshold of that bracket (scan first with :func:`limits` to
    see whether there is more than one).

    Parameters
    ----------
    low, high : float
        Initial bracket, N: the swing-up must fail under ``low`` and succeed under ``high``.
    resolution : float
        Stop when ``high - low <= resolution``, N.
    x0, x_max, t_final, params, controller, tolerance, rtol, atol, output_dt
        As for :func:`limits` (one track limit).

    Returns
    -------
    (float, float)
        The final bracket ``(fails, succeeds)``, N.

    Raises
    ------
    ValueError
        If ``low >= high``, a bound is not positive, or the bracket does not
        hold (success at ``low`` or failure at ``high``).

    Examples
    --------
    >>> lo, hi = smallest_force(low=1.0, high=400.0, resolution=200.0, t_final=10.0)
    >>> lo < hi <= 400.0 and hi - lo <= 200.0
    True
    """
    low, high = positive("low", low, "N"), positive("high", high, "N")
    resolution = positive("resolution", resolution, "N")
    if low >= high:
        raise ValueError(f"low ({low:g} N) must be below high ({high:g} N)")
    start = _x0(x0)
    base = RunSettings(
        t_final=t_final, params=params, controller=controller, tolerance=tolerance, rtol=rtol, atol=atol,
        output_dt=output_dt, x_max=x_max, chunk_size=1,
    )  # fmt: skip

    def succeeds(u: float) -> bool:
        return bool(run_chunk(with_limits(base, u, base.x_max), start[None, :])["success"][0])

    if succeeds(low):
        raise ValueError(f"the swing-up already succeeds at low = {low:g} N; lower it")
    if not succeeds(high):
        raise ValueError(f"the swing-up fails at high = {high:g} N; raise it")
    while high - low > resolution:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if succeeds(middle) else (middle, high)
    return low, high
