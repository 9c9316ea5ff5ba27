"""Basins of attraction of the upright equilibrium: a grid over a plane of initial states, or Monte Carlo in 4-D.

Every run starts at ``base_state`` with two of its components swept
(default: ``theta0`` over [-pi, pi] and ``thetadot0`` over [-10, 10] rad/s,
``x0 = xdot0 = 0``) and is judged by the common rules of
:mod:`pendulum.studies._runs` (success: "converged" at ``t_final`` and never off
the track).  Note that theta0 = +-pi, thetadot0 = 0 with ``x0 = xdot0 = 0`` is
the hanging *equilibrium* of law (9) (zero force, so it never moves): the
paper's case 1 starts at ``x0 = 0.01`` for that reason.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum.model import Controller, Params, Unified
from pendulum.simulation import Tolerance
from pendulum.studies._runs import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    STATE_COORDS,
    Group,
    RunSettings,
    add_run_variables,
    check_runs,
    count,
    run_groups,
    settings_attrs,
    state_rows,
    wilson_interval,
)

__all__ = ["DEFAULT_BOX", "PLANE_RANGES", "basin", "basin_monte_carlo", "check_plane", "check_ranges"]

#: Default range of each initial-state coordinate when it is swept (m, rad, m/s, rad/s).
PLANE_RANGES: dict[str, tuple[float, float]] = {
    "x0": (-2.0, 2.0),
    "theta0": (-math.pi, math.pi),
    "xdot0": (-5.0, 5.0),
    "thetadot0": (-10.0, 10.0),
}

#: Default 4-D box of :func:`basin_monte_carlo` (m, rad, m/s, rad/s).
DEFAULT_BOX: dict[str, tuple[float, float]] = {
    "x0": (-1.0, 1.0),
    "theta0": (-math.pi, math.pi),
    "xdot0": (-2.0, 2.0),
    "thetadot0": (-10.0, 10.0),
}


def check_plane(plane, name: str = "plane") -> tuple[str, str]:
    """``plane`` as two distinct names of initial-state coordinates, else ValueError naming the bad one.

    Parameters
    ----------
    plane : sequence of str
        Two of ``x0, theta0, xdot0, thetadot0``.
    name : str
        The argument's name, for the message (the command line passes ``"--plane"``).

    Returns
    -------
    (str, str)

    Raises
    ------
    ValueError
        For an unknown or repeated name, or not exactly two.

    Examples
    --------
    >>> check_plane(["x0", "theta0"])
    ('x0', 'theta0')
    >>> check_plane(("theta", "thetadot0"))
    Traceback (most recent call last):
    ...
    ValueError: plane: unknown coordinate 'theta'; expected two of x0, theta0, xdot0, thetadot0
    """
    if isinstance(plane, str) or not isinstance(plane, Sequence) or len(plane) != 2:
        raise ValueError(f"{name} must be two names of {', '.join(STATE_COORDS)}, got {plane!r}")
    for coordinate in plane:
        if coordinate not in STATE_COORDS:
            raise ValueError(f"{name}: unknown coordinate {coordinate!r}; expected two of {', '.join(STATE_COORDS)}")
    if plane[0] == plane[1]:
        raise ValueError(f"{name}: give two different coordinates, got {plane[0]!r} twice")
    return (str(plane[0]), str(plane[1]))


def check_ranges(
    ranges: Mapping[str, Sequence[float]] | None, names: Sequence[str], defaults: Mapping[str, tuple[float, float]]
) -> dict[str, tuple[float, float]]:
    """The (low, high) range of each of ``names``: from ``ranges`` where given, else ``defaults``.

    Raises ValueError for a name not among ``names``, a range that is not two
    finite numbers, or ``low >= high`` (swapped ends).

    Examples
    --------
    >>> check_ranges({"theta0": (-1, 1)}, ["theta0"], PLANE_RANGES)
    {'theta0': (-1.0, 1.0)}
    >>> check_ranges({"theta0": (1, -1)}, ["theta0"], PLANE_RANGES)
    Traceback (most recent call last):
    ...
    ValueError: ranges['theta0']: low must be below high, got (1.0, -1.0) (swapped?)
    """
    ranges = {} if ranges is None else dict(ranges)
    for name in ranges:
        if name not in names:
            raise ValueError(f"ranges: {name!r} is not swept here; expected some of {', '.join(names)}")
    out = {}
    for name in names:
        value = ranges.get(name, defaults[name])
        try:
            low, high = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f"ranges[{name!r}] must be two numbers (low, high), got {value!r}") from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise ValueError(f"ranges[{name!r}] must be finite, got {(low, high)!r}")
        if low >= high:
            raise ValueError(f"ranges[{name!r}]: low must be below high, got {(low, high)!r} (swapped?)")
        out[name] = (low, high)
    return out


def _shape(shape, dims: int, what: str = "shape") -> tuple[int, ...]:
    """A grid shape: an int (every axis) or ``dims`` ints, each >= 1."""
    if isinstance(shape, (int, np.integer)) and not isinstance(shape, bool):
        shape = (shape,) * dims
    if isinstance(shape, str) or not isinstance(shape, Sequence) or len(shape) != dims:
        raise ValueError(f"{what} must be an integer or {dims} integers, got {shape!r}")
    sizes = tuple(count(f"{what}[{k}]", n) for k, n in enumerate(shape))
    check_runs(math.prod(sizes), what)
    return sizes


def _base_state(base_state) -> np.ndarray:
    state = np.asarray(base_state, dtype=float)
    if state.shape != (4,) or not np.isfinite(state).all():
        raise ValueError(f"base_state must be 4 finite numbers [x, theta, xdot, thetadot], got {base_state!r}")
    return state


def basin(
    shape: int | Sequence[int] = (201, 201),
    *,
    plane: Sequence[str] = ("theta0", "thetadot0"),
    ranges: Mapping[str, Sequence[float]] | None = None,
    base_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    t_final: float = 30.0,
    params: Params = Params(),
    controller: Controller = Unified(),
    tolerance: Tolerance = Tolerance(),
    u_max: float | None = None,
    x_max: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    output_dt: float = 0.02,
    chunk_size: int = 1024,
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """The basin of attraction of upright on a grid over a plane of initial states.

    Parameters
    ----------
    shape : int or (int, int)
        Grid points along ``plane[0]`` and ``plane[1]`` (default 201 x 201).
    plane : (str, str)
        The two swept initial-state coordinates, of ``x0, theta0, xdot0,
        thetadot0`` (m, rad, m/s, rad/s).
    ranges : mapping, optional
        ``{name: (low, high)}`` of the swept coordinates (default
        :data:`PLANE_RANGES`), both ends included.
    base_state : sequence of 4 float
        The initial state's components that are not swept.
    t_final : float
        Horizon, s.
    params : Params
        The plant.
    controller : Controller
        The law and its gains (default law (9) with the paper's gains, x_ref = 0).
    tolerance : Tolerance
        Thresholds of "converged".
    u_max, x_max : float, optional
        Force limit, N, and track half-length (``|x| <= x_max``), m; None or inf: none.
    rtol, atol : float
        Local tolerances of DOPRI5 (see :class:`~pendulum.studies.RunSettings`).
    output_dt : float
        Output grid of the metrics, s.
    chunk_size : int
        Runs per chunk (one call of :func:`pendulum.simulate_batch`, and one executor task).
    executor : concurrent.futures.Executor, optional
        Where to run the chunks (default: this process, all cores).  A dask
        executor (``Client.get_executor()``) is watched: the study fails if its
        scheduler is lost or it has no workers for 10 s.
    chunk_timeout : float, optional
        Most seconds to wait on ``executor`` for the next chunk's result
        (default: 60 s plus 10 ms per run and simulated second of a chunk,
        ~100 times what one worker thread takes; inf: no bound).
    progress : bool
        Show a progress bar on stderr when it is a terminal.

    Returns
    -------
    xarray.Dataset
        Coordinates ``plane[0]``, ``plane[1]``; the per-run variables of
        :data:`~pendulum.studies.RUN_VARIABLES`; attrs ``study = "basin"``,
        the settings, ``success_rate``, ``runaway_fraction`` (diverged or
        non-finite) and ``counts`` (JSON).

    Raises
    ------
    TypeError
        If ``params``, ``controller``, ``tolerance`` or ``executor`` has the wrong type.
    ValueError
        For a bad shape, plane, range, base state, limit, tolerance or
        chunk_timeout, or a grid beyond :data:`~pendulum.studies.MAX_STUDY_RUNS`.
    ClusterError
        If ``executor`` gives no result within ``chunk_timeout``, or its dask
        scheduler or all of its workers are lost.

    Examples
    --------
    >>> ds = basin((3, 3), t_final=20.0, progress=False)
    >>> ds.success.dims, int(ds.success.sum())
    (('theta0', 'thetadot0'), 9)
    >>> ds.status.sel(theta0=0.0, thetadot0=0.0).item()
    'converged'
    """
    plane = check_plane(plane)
    shape = _shape(shape, 2)
    ranges = check_ranges(ranges, plane, PLANE_RANGES)
    base = _base_state(base_state)
    settings = RunSettings(
        t_final=t_final, params=params, controller=controller, tolerance=tolerance, rtol=rtol, atol=atol,
        output_dt=output_dt, u_max=u_max, x_max=x_max, chunk_size=chunk_size,
    )  # fmt: skip
    axes = {name: np.linspace(*ranges[name], n) for name, n in zip(plane, shape, strict=True)}
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    x0 = state_rows(base, {name: grid.ravel() for name, grid in zip(plane, mesh, strict=True)})
    values = run_groups(
        [Group(settings, x0)], executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="basin"
    )
    return grid_dataset(
        "basin", settings, axes, values,
        plane=json.dumps(list(plane)), base_state=base, grid=json.dumps(list(shape)),
        ranges=json.dumps(ranges), seed="none",
    )  # fmt: skip


def grid_dataset(study: str, settings: RunSettings, axes: dict[str, np.ndarray], values: dict, **extra):
    """A study Dataset on the grid ``axes`` (dims in order) with the per-run ``values`` and summary attrs."""
    import xarray as xr

    shape = tuple(a.size for a in axes.values())
    dataset = xr.Dataset(coords={name: (name, a) for name, a in axes.items()})
    add_run_variables(dataset, values, tuple(axes), shape)
    dataset.attrs = settings_attrs(settings, study=study, **summary_attrs(values), **extra)
    return dataset


def summary_attrs(values: dict) -> dict:
    """Success rate (with its 95 % Wilson interval), runaway fraction and status counts of per-run ``values``."""
    status, success = values["status"], values["success"]
    n, k = int(status.size), int(np.count_nonzero(success))
    statuses = ("converged", "unsettled", "diverged", "non-finite", "failed", "off-track")
    low, high = wilson_interval(k, n)
    return {
        "runs": n,
        "success_rate": k / n,
        "success_ci_low": low,
        "success_ci_high": high,
        "runaway_fraction": float(np.count_nonzero(np.isin(status, ("diverged", "non-finite"))) / n),
        "counts": json.dumps({name: int(np.count_nonzero(status == name)) for name in statuses}),
    }


def basin_monte_carlo(
    n: int,
    *,
    box: Mapping[str, Sequence[float]] | None = None,
    seed: int = 0,
    t_final: float = 30.0,
    params: Params = Params(),
    controller: Controller = Unified(),
    tolerance: Tolerance = Tolerance(),
    u_max: float | None = None,
    x_max: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    output_dt: float = 0.02,
    chunk_size: int = 1024,
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """The success rate from initial states drawn uniformly from a 4-D box, with its 95 % Wilson interval.

    Parameters
    ----------
    n : int
        Number of samples (>= 1).
    box : mapping, optional
        ``{name: (low, high)}`` for some of ``x0, theta0, xdot0, thetadot0``;
        the others from :data:`DEFAULT_BOX`.
    seed : int
        Seed of ``numpy.random.default_rng`` (the samples depend on it only).
    t_final, params, controller, tolerance, u_max, x_max, rtol, atol, output_dt, chunk_size, executor, chunk_timeout,
    progress
        As for :func:`basin`.

    Returns
    -------
    xarray.Dataset
        Dimension ``sample``, the sampled states as coordinates ``x0 ...
        thetadot0`` along it, the per-run variables; attrs ``study =
        "basin_monte_carlo"``, ``success_rate``, ``success_ci_low``,
        ``success_ci_high`` (Wilson, 95 %), ``box``, ``seed``.

    Raises
    ------
    TypeError, ValueError
        As for :func:`basin`; ValueError also for ``n < 1`` or a bad box.

    Examples
    --------
    >>> ds = basin_monte_carlo(8, box={"theta0": (-0.3, 0.3)}, seed=1, t_final=20.0, progress=False)
    >>> ds.sizes["sample"], ds.attrs["success_rate"], ds.attrs["success_ci_low"] > 0.6
    (8, 1.0, True)
    """
    n = count("n", n)
    check_runs(n, "n")
    seed = count("seed", seed, minimum=0)
    box = check_ranges(box, STATE_COORDS, DEFAULT_BOX)
    settings = RunSettings(
        t_final=t_final, params=params, controller=controller, tolerance=tolerance, rtol=rtol, atol=atol,
        output_dt=output_dt, u_max=u_max, x_max=x_max, chunk_size=chunk_size,
    )  # fmt: skip
    rng = np.random.default_rng(seed)
    low = np.array([box[name][0] for name in STATE_COORDS])
    high = np.array([box[name][1] for name in STATE_COORDS])
    x0 = rng.uniform(low, high, size=(n, 4))
    values = run_groups(
        [Group(settings, x0)],
        executor=executor,
        chunk_timeout=chunk_timeout,
        progress=progress,
        desc="basin (Monte Carlo)",
    )
    return sample_dataset(
        "basin_monte_carlo", settings, {name: x0[:, k] for k, name in enumerate(STATE_COORDS)}, values,
        box=json.dumps(box), seed=seed, grid=json.dumps([n]),
    )  # fmt: skip


def sample_dataset(study: str, settings: RunSettings, samples: dict[str, np.ndarray], values: dict, **extra):
    """A study Dataset over the dimension ``sample`` with the sampled coordinates and per-run ``values``."""
    import xarray as xr

    n = next(iter(samples.values())).size
    coords = {"sample": ("sample", np.arange(n))}
    coords.update({name: ("sample", v) for name, v in samples.items()})
    dataset = xr.Dataset(coords=coords)
    add_run_variables(dataset, values, ("sample",), (n,))
    dataset.attrs = settings_attrs(settings, study=study, **summary_attrs(values), **extra)
    return dataset
