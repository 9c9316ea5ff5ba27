"""Actuator and track limits: swing-up from hanging, and a coarse basin, against u_max and x_max.

Each (u_max, x_max) pair is one group of runs sharing the force limit
(``|u| <= u_max``, the saturated law is simulated) and the track
(``|x| <= x_max``, leaving it is failure): the swing-up from ``x0`` (default
the paper's case 1) and a coarse grid over a plane of initial states.  Note
that every distinct ``u_max`` is a distinct closed loop, compiled once (a
second or two) and cached on disk.

On another plant (``settings.params = pendulum.plant(name).Params()``) ``u_max`` limits its input (a
torque in N m on the Furuta pendulum) and ``x_max`` its track coordinate (the Furuta arm's angle, rad);
the default start is hanging at rest with the track coordinate 0.01 off
(:func:`pendulum.studies._plants.hanging_start`), the basin's plane and ranges are the plant's
(:func:`pendulum.studies.basin`), and the default limits are the cart-pole's numbers, in those units.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum._validate import limit
from pendulum.errors import InputError
from pendulum.studies._basin import _shape, check_plane, check_ranges, summary_attrs
from pendulum.studies._options import check_runs_option, parse_grid, parse_limit_list
from pendulum.studies._plants import default_plane, plane_ranges, state_coords, track_unit, upright_state
from pendulum.studies._robustness import _start
from pendulum.studies._runs import (
    RUN_VARIABLES,
    Group,
    RunSettings,
    add_run_variables,
    check_runs,
    check_settings,
    positive,
    run_chunk,
    run_groups,
    settings_attrs,
    state_rows,
)

__all__ = [
    "DEFAULT_U_MAX",
    "DEFAULT_X_MAX",
    "add_limits_options",
    "limits",
    "limits_arguments",
    "limits_report",
    "limits_variables",
    "smallest_force",
]

#: Default force limits of :func:`limits`: 15 values log-spaced from 10 to 500 N.
DEFAULT_U_MAX: tuple[float, ...] = tuple(np.geomspace(10.0, 500.0, 15).tolist())

#: Default track half-lengths of :func:`limits`, m (inf: no track limit).
DEFAULT_X_MAX: tuple[float, ...] = (0.5, 1.0, 2.0, math.inf)

#: Default duration of the optimal reference's swing-up in :func:`limits`, s: a few swings (law (9) and the
#: energy-LQR take 1-5 s to swing up where they do), an NLP IPOPT solves in seconds.
DEFAULT_OPTIMAL_HORIZON = 5.0

#: Transcription intervals per second of the reference's horizon (50 ms each).
REFERENCE_INTERVALS_PER_SECOND = 20


def _limits(values, name: str, unit: str) -> np.ndarray:
    if isinstance(values, (int, float, np.integer, np.floating)) and not isinstance(values, bool):
        values = [values]
    if isinstance(values, str) or not isinstance(values, Sequence | np.ndarray) or len(values) == 0:
        raise InputError(f"{name} must be a non-empty sequence of limits in {unit}, got {values!r}")
    out = []
    for v in values:
        checked = limit("", name, v, unit=unit, allow_inf=True)
        out.append(math.inf if checked is None else checked)  # None: no limit, as inf
    array = np.asarray(out, dtype=float)
    if np.unique(array).size != array.size:
        raise InputError(f"{name}: a value is given twice in {array.tolist()!r}")
    return array


def _unswept(settings: RunSettings, what: str) -> RunSettings:
    """``settings`` checked, and without a force limit (``what`` sweeps or bisects it)."""
    settings = check_settings(settings)
    if settings.u_max is not None:
        raise InputError(
            f"settings.u_max: {what} sets the force limit itself; leave RunSettings.u_max None "
            f"(got {settings.u_max:g} N) and give the force limits to {what}"
        )
    return settings


def limits(
    u_max: Sequence[float] = DEFAULT_U_MAX,
    x_max: Sequence[float] = DEFAULT_X_MAX,
    *,
    shape: int | Sequence[int] = (21, 21),
    plane: Sequence[str] | None = None,
    ranges: Mapping[str, Sequence[float]] | None = None,
    x0: Sequence[float] | None = None,
    optimal_horizon: float | None = DEFAULT_OPTIMAL_HORIZON,
    optimal_intervals: int | None = None,
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """Swing-up from ``x0`` and a coarse basin for every force limit ``u_max`` and track half-length ``x_max``.

    Beside the controller's results, the *optimal reference*: on each track, the least peak force with which
    any open-loop input swings the plant up from ``x0`` to upright at rest within ``optimal_horizon``
    (:func:`pendulum.optimal.swing_up`, objective ``"force"``, sought below the grid's largest finite
    ``u_max``; IPOPT's local optima, so an upper bound of the least force there is), and the least force
    limit of the grid under which the controller swings up from ``x0`` within ``settings.t_final``.

    Parameters
    ----------
    u_max : sequence of float
        Force limits, N (inf: unsaturated); default :data:`DEFAULT_U_MAX`.  Another plant's input limits,
        in its input's unit.
    x_max : sequence of float
        Track half-lengths, m (inf: none); default :data:`DEFAULT_X_MAX`.  Another plant's limits of its
        track coordinate, in its unit (rad for the Furuta arm).
    shape : int or (int, int)
        The coarse basin grid over ``plane`` (default 21 x 21).
    plane, ranges
        As for :func:`pendulum.studies.basin` (``x0 = xdot0 = 0`` off the plane: the upright state).
    x0 : sequence of float, optional
        The swing-up start (default the paper's case 1, :data:`~pendulum.studies.PAPER_START`; another
        plant's: hanging at rest with its track coordinate 0.01 off).
    optimal_horizon : float or None
        The fixed duration of the optimal reference's swing-up, s (default
        :data:`DEFAULT_OPTIMAL_HORIZON`; None: no reference).  A longer horizon allows more swings and less
        force, and a larger NLP (IPOPT takes ~5 s at 5 s and 100 intervals, ~40 s at 10 s and 200).
    optimal_intervals : int or None
        Its transcription's intervals (default: 20 per second of ``optimal_horizon``).
    settings : RunSettings
        As for :func:`pendulum.studies.basin`, without limits: the study sets
        ``u_max`` and ``x_max`` of each group of runs, so ``settings.u_max``
        and ``settings.x_max`` must be None.
    executor, chunk_timeout, progress
        As for :func:`pendulum.studies.basin`.

    Returns
    -------
    xarray.Dataset
        Coordinates ``u_max``, ``x_max`` and the plane's two; the per-run
        variables over all four (the basin), the same variables prefixed
        ``hanging_`` over (u_max, x_max) for the swing-up from ``x0``,
        ``basin_success_rate`` over (u_max, x_max), ``least_force`` over
        ``x_max`` (the controller's), and with a reference ``optimal_least_force``
        and ``optimal_solved`` over ``x_max``; attrs ``study = "limits"``.

    Raises
    ------
    InputError
        As for :func:`pendulum.studies.basin`; also for a limit that is not
        positive or is given twice, and for ``settings`` with a limit.

    Examples
    --------
    >>> ds = limits([1.0, 1e6], [math.inf], shape=2, optimal_horizon=None, settings=RunSettings(t_final=10.0),
    ...             progress=False)
    >>> ds.hanging_success.sel(x_max=math.inf).values.tolist()
    [False, True]
    """
    u_values = _limits(u_max, "u_max", "N")
    x_values = _limits(x_max, "x_max", "m")
    base = _unswept(settings, "limits")
    owner = base.plant
    coords = state_coords(owner)
    plane = check_plane(default_plane(owner) if plane is None else plane, coords=coords)
    shape = _shape(shape, 2)
    check_runs(u_values.size * x_values.size * (math.prod(shape) + 1), "limits")
    ranges = check_ranges(ranges, plane, plane_ranges(owner))
    start = _start(x0, owner)
    if base.x_max is not None:
        raise InputError(
            f"settings.x_max: limits sets the track half-length itself; leave RunSettings.x_max None "
            f"(got {base.x_max:g} m) and give the track half-lengths to limits"
        )
    axes = {name: np.linspace(*ranges[name], n) for name, n in zip(plane, shape, strict=True)}
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    grid = state_rows(upright_state(owner), {name: g.ravel() for name, g in zip(plane, mesh, strict=True)}, coords)
    runs = np.concatenate([start[None, :], grid])
    horizon, intervals = _reference_options(optimal_horizon, optimal_intervals)
    groups = [Group(base.replace(u_max=u, x_max=x), runs) for u in u_values for x in x_values]
    values = run_groups(groups, executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="limits")
    dataset = _dataset(base, u_values, x_values, axes, values, shape, plane, ranges, start)
    if horizon is not None:
        finite = u_values[np.isfinite(u_values)]
        bound = float(finite.max()) if finite.size else max(DEFAULT_U_MAX)  # the forces the study asks about
        reference = _optimal_reference(x_values, horizon, intervals, bound, base.params, start, executor,
                                       chunk_timeout)  # fmt: skip
        _add_reference(dataset, reference, horizon, intervals, owner.input_unit)
    return dataset


def _reference_options(horizon, intervals) -> tuple[float | None, int | None]:
    """``optimal_horizon`` and ``optimal_intervals`` checked (None: no reference)."""
    if horizon is None:
        if intervals is not None:
            raise InputError("optimal_intervals is given without an optimal_horizon; give both, or neither")
        return None, None
    horizon = positive("optimal_horizon", horizon, "s")
    if intervals is None:
        intervals = max(10, math.ceil(REFERENCE_INTERVALS_PER_SECOND * horizon))
    if isinstance(intervals, bool) or not isinstance(intervals, (int, np.integer)) or not 2 <= intervals <= 5000:
        raise InputError(f"optimal_intervals must be an integer from 2 to 5000, got {intervals!r}")
    return horizon, int(intervals)


def _optimal_reference(x_values, horizon, intervals, bound, params, start, executor, chunk_timeout) -> list[dict]:
    """The least open-loop force up to ``bound`` on each track (one task: the tracks warm-start each other,
    shortest first)."""
    from pendulum.studies._optimal import CELL_TIMEOUT, least_force_row
    from pendulum.studies._runs import _progress_bar, _wait_all, _watch, check_chunk_timeout

    arguments = {"horizon": horizon, "intervals": intervals, "params": params, "start": start, "bound": bound}
    tracks = [float(x) for x in x_values]
    if executor is None:
        return least_force_row(tracks, **arguments)
    timeout = check_chunk_timeout(CELL_TIMEOUT * len(tracks) if chunk_timeout is None else chunk_timeout)
    future = executor.submit(least_force_row, tracks, **arguments)
    bar = _progress_bar(1, False, "optimal reference")
    try:
        _wait_all([future], [1], bar, timeout, _watch(executor))
    finally:
        future.cancel()
        bar.close()
    return future.result()


def _add_reference(dataset, reference: list[dict], horizon: float, intervals: int, unit: str = "N") -> None:
    """The optimal reference's variables over ``x_max`` (``unit``: the plant's input's), and its attrs."""
    dataset["optimal_least_force"] = ("x_max", np.array([cell["least_force"] for cell in reference], dtype=float))
    dataset["optimal_least_force"].attrs = {
        "units": unit,
        "long_name": f"least peak |u| of an open-loop swing-up from x0 to upright at rest in {horizon:g} s "
        "(IPOPT, a local optimum: an upper bound; NaN: none found)",
    }
    dataset["optimal_solved"] = ("x_max", np.array([cell["solved"] for cell in reference], dtype=bool))
    dataset["optimal_solved"].attrs = {"units": "1", "long_name": "IPOPT solved the least-force problem"}
    dataset.attrs.update(optimal_horizon=horizon, optimal_intervals=intervals, optimal_transcription="radau")


def add_limits_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study limits``."""
    parser.add_argument("--grid", help="number of u_max values log-spaced over 10..500 N (default 15)")
    parser.add_argument("--u-max", help="force limits, N, comma-separated (inf: none); overrides --grid")
    parser.add_argument("--x-max", default="0.5,1,2,inf", help="track half-lengths, m (default: %(default)s)")
    parser.add_argument("--basin-grid", default="21x21", help="coarse basin grid, NxM (default: %(default)s)")
    parser.add_argument(
        "--optimal-horizon", default=str(DEFAULT_OPTIMAL_HORIZON),
        help="duration of the optimal reference's open-loop swing-up, s (default: %(default)s; none: no reference)",
    )  # fmt: skip


def limits_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`limits` from ``pendulum study limits``'s options, checked."""
    if args.u_max is not None:
        u_max = parse_limit_list(args.u_max, "--u-max", "N")
    else:
        u_max = np.geomspace(10.0, 500.0, parse_grid(args.grid, 1, (15,))[0]).tolist()
    x_max = parse_limit_list(args.x_max, "--x-max", "m")
    shape = parse_grid(args.basin_grid, 2, (21, 21), "--basin-grid")
    check_runs_option(math.prod(shape), "--basin-grid")
    check_runs_option(len(u_max) * len(x_max) * (math.prod(shape) + 1), "--u-max x --x-max x --basin-grid")
    horizon = args.optimal_horizon.strip().lower()
    if horizon in ("none", "0", ""):
        optimal_horizon = None
    else:
        try:
            optimal_horizon = float(horizon)
        except ValueError:
            raise InputError(
                f"--optimal-horizon must be a positive number of seconds or none, got {args.optimal_horizon!r}"
            ) from None
        if not (math.isfinite(optimal_horizon) and optimal_horizon > 0):
            raise InputError(
                f"--optimal-horizon must be a positive number of seconds or none, got {args.optimal_horizon!r}"
            )
    return {"u_max": u_max, "x_max": x_max, "shape": shape, "optimal_horizon": optimal_horizon, "settings": settings}


def limits_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables every :func:`limits` Dataset holds, and their dims."""
    dims = ("u_max", "x_max", *json.loads(attrs["plane"]))
    expected = {name: dims for name in RUN_VARIABLES}
    expected.update({f"hanging_{name}": dims[:2] for name in RUN_VARIABLES})
    expected["basin_success_rate"] = dims[:2]
    expected["least_force"] = ("x_max",)
    if "optimal_horizon" in attrs:
        expected.update(optimal_least_force=("x_max",), optimal_solved=("x_max",))
    return expected


def limits_report(dataset) -> dict:
    """What ``pendulum study limits --json`` adds to the summary: the rates over (u_max, x_max), the least forces."""

    def numbers(values):
        return [None if math.isnan(v) else v for v in values.tolist()]

    reference = {}
    if "optimal_least_force" in dataset:
        reference = {"optimal_least_force": numbers(dataset.optimal_least_force.values),
                     "optimal_horizon": float(dataset.attrs["optimal_horizon"])}  # fmt: skip
    return {
        "least_force": numbers(dataset.least_force.values),
        **reference,
        "basin_success_rate": dataset.basin_success_rate.values.tolist(),
        "hanging_success": dataset.hanging_success.values.tolist(),
        "hanging_swing_up_time": [
            [None if math.isnan(v) else v for v in row] for row in dataset.hanging_swing_up_time.values.tolist()
        ],
    }


def _dataset(base, u_values, x_values, axes, values, shape, plane, ranges, start):
    import xarray as xr

    pairs = (u_values.size, x_values.size)
    per_group = math.prod(shape) + 1
    coords = {"u_max": ("u_max", u_values), "x_max": ("x_max", x_values)}
    coords.update({name: (name, a) for name, a in axes.items()})
    dataset = xr.Dataset(coords=coords)
    reshaped = {key: v.reshape(*pairs, per_group) for key, v in values.items()}
    grid = {k: v[:, :, 1:] for k, v in reshaped.items()}
    owner = base.plant
    add_run_variables(dataset, grid, ("u_max", "x_max", *axes), (*pairs, *shape), owner)
    for key, v in reshaped.items():
        dataset[f"hanging_{key}"] = (("u_max", "x_max"), v[:, :, 0])
        dataset[f"hanging_{key}"].attrs.update(dataset[key].attrs)
        if "long_name" in dataset[key].attrs:
            dataset[f"hanging_{key}"].attrs["long_name"] = f"{dataset[key].attrs['long_name']}, from hanging"
    # the least force limit of the grid that swings up from x0 (success need not be monotone in u_max)
    hanging = dataset.hanging_success.values
    least = [float(u_values[hanging[:, j]].min()) if hanging[:, j].any() else math.nan for j in range(x_values.size)]
    dataset["least_force"] = ("x_max", np.array(least, dtype=float))
    dataset["least_force"].attrs = {
        "units": owner.input_unit,
        "long_name": "the smallest u_max of the grid under which the controller swings up from x0 (NaN: none)",
    }
    dataset["basin_success_rate"] = dataset.success.mean(dim=tuple(axes))
    dataset["basin_success_rate"].attrs = {"units": "1", "long_name": "fraction of the coarse basin that succeeds"}
    dataset["u_max"].attrs["units"] = owner.input_unit
    dataset["x_max"].attrs["units"] = track_unit(owner)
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
    x0: Sequence[float] | None = None,
    settings: RunSettings = RunSettings(),
) -> tuple[float, float]:
    """Bisect the force limit at which the swing-up from ``x0`` still succeeds.

    Success need not be monotonic in ``u_max``; the bisection keeps the
    invariant "fails at the lower end, succeeds at the upper end" and so
    returns *a* threshold of that bracket (scan first with :func:`limits` to
    see whether there is more than one).  Not a registered study: it returns
    a bracket, not a Dataset.

    Parameters
    ----------
    low, high : float
        Initial bracket, N: the swing-up must fail under ``low`` and succeed under ``high``.
    resolution : float
        Stop when ``high - low <= resolution``, N.
    x0 : sequence of float, optional
        The swing-up start (default the paper's case 1; another plant's: hanging, its track coordinate 0.01
        off).
    settings : RunSettings
        As for :func:`pendulum.studies.basin`; ``settings.x_max`` is the one
        track limit, and ``settings.u_max`` must be None (it is bisected).

    Returns
    -------
    (float, float)
        The final bracket ``(fails, succeeds)``, N.

    Raises
    ------
    InputError
        If ``low >= high``, a bound is not positive, ``settings.u_max`` is
        set, or the bracket does not hold (success at ``low`` or failure at
        ``high``).

    Examples
    --------
    >>> lo, hi = smallest_force(low=1.0, high=400.0, resolution=200.0, settings=RunSettings(t_final=10.0))
    >>> lo < hi <= 400.0 and hi - lo <= 200.0
    True
    """
    low, high = positive("low", low, "N"), positive("high", high, "N")
    resolution = positive("resolution", resolution, "N")
    if low >= high:
        raise InputError(f"low ({low:g} N) must be below high ({high:g} N)")
    base = _unswept(settings, "smallest_force")
    start = _start(x0, base.plant)

    def succeeds(u: float) -> bool:
        return bool(run_chunk(base.replace(u_max=u), start[None, :])["success"][0])

    if succeeds(low):
        raise InputError(f"the swing-up already succeeds at low = {low:g} N; lower it")
    if not succeeds(high):
        raise InputError(f"the swing-up fails at high = {high:g} N; raise it")
    while high - low > resolution:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if succeeds(middle) else (middle, high)
    return low, high
