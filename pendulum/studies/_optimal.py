"""The limits of the possible: the least swing-up time over a grid of force limits and track half-lengths.

Each (u_max, x_max) cell is one optimal-control problem, solved by :func:`pendulum.optimal.swing_up`
(direct transcription, IPOPT) from hanging at rest to upright at rest, with the horizon free up to
``settings.t_final``.  The problem is not convex: each cell is solved from several starts (the straight-line
guesses of :data:`T_GUESSES` horizons, and the solution of the same force limit on the next shorter track,
which is feasible on this one), and the best local optimum is kept; where none of these is solved (a weak
motor needs several swings, which no straight line suggests), from a least-force swing-up of a fixed horizon
(:data:`FORCE_HORIZONS`) whose peak force is within the cell's limit.  A cell where no start is solved gets
NaN: within the transcription and the horizon no swing-up was found there, which is not a proof that none
exists.  One force limit (a row over the tracks) is one task: locally one after the other, or on any
``concurrent.futures.Executor`` with every wait bounded, as the other studies' chunks.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum.errors import InputError, InputTypeError
from pendulum.studies._limits import _limits
from pendulum.studies._options import parse_limit_list
from pendulum.studies._plants import coordinate_attrs, is_cartpole, track_unit
from pendulum.studies._runs import (
    RunSettings,
    _progress_bar,
    _wait_all,
    _watch,
    check_chunk_timeout,
    check_settings,
    settings_attrs,
)

__all__ = [
    "DEFAULT_OPTIMAL_U_MAX",
    "DEFAULT_OPTIMAL_X_MAX",
    "T_GUESSES",
    "add_optimal_options",
    "optimal",
    "optimal_arguments",
    "optimal_report",
    "optimal_variables",
]

#: Default force limits of :func:`optimal`, N.
DEFAULT_OPTIMAL_U_MAX: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0, 80.0)

#: Default track half-lengths of :func:`optimal`, m (inf: no track limit).
DEFAULT_OPTIMAL_X_MAX: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, math.inf)

#: Default transcription intervals of :func:`optimal`.  Not for accuracy alone (at 20 N, +-0.5 m the least time
#: at 60 intervals is within 0.1 % of its value at 150), but for the starts: at 60 intervals the default grid's
#: 5 N row and its 0.25 m cells at 10 and 40 N ended in local optima 29 % to 180 % longer than at 150 (550 s
#: for the 25 cells on 2 cores, against 277 s at 60).
DEFAULT_INTERVALS = 150

#: Horizons of the straight-line initial guesses tried in turn, s (the second where IPOPT fails from the first).
T_GUESSES: tuple[float, ...] = (2.0, 5.0)

#: The bounds, as fractions of the largest, under which each least-force problem is solved from the straight
#: line (500, 100 and 20 N for the limits study's default grid).
BOUND_FRACTIONS: tuple[float, ...] = (1.0, 0.2, 0.04)

#: Fixed horizons, s, of the least-force swing-ups tried as starts where the straight lines fail (IPOPT takes
#: ~6 s at 5 s and 100 intervals, ~40 s at 10 s and 200).
FORCE_HORIZONS: tuple[float, ...] = (5.0, 10.0)

#: Seconds one cell may take on an executor (a row: this times its tracks) before the study fails (IPOPT takes
#: ~1-10 s per start at 100 intervals).
CELL_TIMEOUT = 600.0

_VARIABLES = {
    "min_time": ("s", "least swing-up time from hanging to upright at rest (NaN: none found)"),
    "solved": ("1", "IPOPT solved the least-time problem"),
    "peak_x": ("m", "largest |x| of the optimal trajectory at its nodes"),
    "iterations": ("1", "IPOPT iterations of the solution kept (where none: of the last attempt)"),
    "solve_s": ("s", "IPOPT wall time of the solution kept (where none: of the last attempt)"),
}


def _over_tracks(x_values: list[float], solve, straight_starts: list[dict], better, fallback=None) -> dict:
    """The best solution found for each track half-length, shortest first: each from ``straight_starts`` and from
    the previous (shorter-track) solution, which is feasible on the longer track; the last failure where none is.

    ``solve(x_max, **start)`` returns an OptimalTrajectory or raises InputError; ``better(a, b)`` says a beats b;
    ``fallback(x_max)``, where no start was solved, gives more starts to try.  So the optimum never worsens as
    the track lengthens, local optima of a non-convex problem notwithstanding.
    """
    found: dict[float, object] = {}
    previous = None
    for x_max in sorted(x_values):
        bound = None if math.isinf(x_max) else x_max
        starts = list(straight_starts) + ([{"initial": previous}] if previous is not None else [])
        best, last = None, None
        for start in starts:
            try:
                candidate = solve(bound, **start)
            except InputError as error:  # IPOPT did not solve it from this start
                last = error
                continue
            if best is None or better(candidate, best):
                best = candidate
        for start in fallback(bound) if best is None and fallback is not None else []:
            try:
                best = solve(bound, **start)
            except InputError as error:
                last = error
        found[x_max] = best if best is not None else last
        previous = best if best is not None else previous
    return found


def _cell(best, value: float, track: int) -> dict:
    """A cell's variables from the solution kept (an OptimalTrajectory) or the last failure (an InputError)."""
    if not hasattr(best, "report"):
        return {"value": math.nan, "solved": False, "peak_x": math.nan, "iterations": math.nan, "solve_s": math.nan}
    return {"value": value, "solved": True, "peak_x": float(np.abs(best.states[:, track]).max()),
            "iterations": float(best.report["iterations"]), "solve_s": float(best.report["solve_s"])}  # fmt: skip


def _solve_row(u_max: float, x_values: list[float], intervals: int, transcription: str, params, t_max: float) -> list:
    """The least-time swing-ups of one force limit over the track half-lengths (a picklable task).

    Each cell is solved from the straight-line guesses of :data:`T_GUESSES` and from the previous (shorter-track)
    cell's solution (:func:`_over_tracks`), and keeps the best solution found.
    """
    from pendulum.model import plant_of
    from pendulum.optimal import swing_up

    def solve(x_max, **start):
        return swing_up(params=params, objective="time", u_max=u_max, x_max=x_max, intervals=intervals,
                        transcription=transcription, t_max=t_max, **start)  # fmt: skip

    def least_force_start(x_max) -> list[dict]:
        """Where the straight lines fail (a weak motor needs several swings): a least-force swing-up of a fixed
        horizon, feasible for this force limit, is a start that already swings."""
        for horizon in FORCE_HORIZONS:
            if horizon > t_max:
                break
            try:  # bounded by the cell's own limit: a plan is a start here only if it keeps it
                plan = swing_up(params=params, objective="force", u_max=u_max, x_max=x_max,
                                t_final=horizon, intervals=max(intervals, math.ceil(20 * horizon)))  # fmt: skip
            except InputError:
                continue
            if plan.value <= u_max:
                return [{"initial": plan}]
        return []

    starts = [{"t_guess": min(guess, t_max)} for guess in T_GUESSES]
    found = _over_tracks(x_values, solve, starts, lambda a, b: a.t_final < b.t_final, least_force_start)
    track = plant_of(params).roles.track
    out = []
    for x_max in x_values:
        best = found[x_max]
        cell = _cell(best, best.t_final if hasattr(best, "report") else math.nan, track)
        cell["min_time"] = cell.pop("value")
        out.append(cell)
    return out


def least_force_row(
    x_values: Sequence[float], *, horizon: float, intervals: int, params, start, bound: float
) -> list[dict]:
    """The least peak force that swings the plant up within ``horizon`` on each track (open loop; a task).

    The ``"force"`` problem of :func:`pendulum.optimal.swing_up` (an epigraph variable bounds ``|u|`` at every
    node) from ``start`` to upright at rest at ``t = horizon``, by Radau collocation, from the straight line
    under the bounds :data:`BOUND_FRACTIONS` of ``bound`` and from the shorter track's solution
    (:func:`_over_tracks`), the least kept.  IPOPT finds local optima of a non-convex problem, and which one
    depends on the bound (below): each value is the least force found, an upper bound of the least force there
    is.

    Parameters
    ----------
    x_values : sequence of float
        Track half-lengths, m (inf: none).
    horizon : float
        The swing-up's fixed duration, s.
    intervals : int
        Transcription intervals over the horizon.
    params : Params
        The plant.
    start : array_like
        The initial state.
    bound : float
        The input limit of the problems, ``|u| <= bound``: the least force is sought below it (NaN where
        none is found).  IPOPT's path, and so the local optimum it finds, depends on it even where it is not
        active: from case 1's start in 5 s on +-2 m, 3.90 N under a 20 N bound, 5.90 N under 100 N and 12.0 N
        under 500 N; so each track is solved under several (:data:`BOUND_FRACTIONS`).

    Returns
    -------
    list of dict
        Per track, in the order given: ``least_force`` (N; NaN: none found), ``solved``, ``peak_x``,
        ``iterations``, ``solve_s``.
    """
    from pendulum.model import plant_of
    from pendulum.optimal import swing_up

    def solve(x_max, bound_fraction: float = 1.0, **warm):
        return swing_up(params=params, objective="force", u_max=bound * bound_fraction, x_max=x_max,
                        t_final=horizon, intervals=intervals, start=start, **warm)  # fmt: skip

    tracks = [float(x) for x in x_values]
    starts = [{"bound_fraction": fraction} for fraction in BOUND_FRACTIONS]
    found = _over_tracks(tracks, solve, starts, lambda a, b: a.value < b.value)
    track = plant_of(params).roles.track
    out = []
    for x_max in tracks:
        best = found[x_max]
        cell = _cell(best, float(best.value) if hasattr(best, "report") else math.nan, track)
        cell["least_force"] = cell.pop("value")
        out.append(cell)
    return out


def optimal(
    u_max: Sequence[float] = DEFAULT_OPTIMAL_U_MAX,
    x_max: Sequence[float] = DEFAULT_OPTIMAL_X_MAX,
    *,
    intervals: int = DEFAULT_INTERVALS,
    transcription: str = "radau",
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """The least swing-up time of the plant for every force limit ``u_max`` and track half-length ``x_max``.

    Parameters
    ----------
    u_max : sequence of float
        Force limits, N (finite); default :data:`DEFAULT_OPTIMAL_U_MAX`.
    x_max : sequence of float
        Track half-lengths, m (inf: none); default :data:`DEFAULT_OPTIMAL_X_MAX`.
    intervals : int
        Intervals of the transcription (default :data:`DEFAULT_INTERVALS`).
    transcription : str
        A name of :data:`pendulum.optimal.TRANSCRIPTIONS` (default Radau collocation).
    settings : RunSettings
        ``settings.params`` is the plant (any plant's: ``pendulum.plant(name).Params()``; ``u_max`` then limits
        its input and ``x_max`` its track coordinate, in their units) and ``settings.t_final`` the longest
        swing-up allowed (the upper
        bound of the free horizon); the controller and the integrator settings do not enter, and the
        limits are this study's own arguments (``settings.u_max`` and ``settings.x_max`` must be None).
    executor : concurrent.futures.Executor, optional
        Where the cells are solved (default: here, one after the other).
    chunk_timeout : float, optional
        Most seconds to wait on ``executor`` for the next force limit's row (default :data:`CELL_TIMEOUT`
        times the number of tracks).
    progress : bool
        Show a progress bar on stderr (only on a terminal).

    Returns
    -------
    xarray.Dataset
        Coordinates ``u_max`` and ``x_max``; ``min_time`` (NaN where no swing-up was found), ``solved``,
        ``peak_x``, ``iterations`` and ``solve_s`` over both; attrs ``study = "optimal"``.

    Raises
    ------
    InputError
        For a limit that is not positive (or an infinite ``u_max``), given twice, settings with a limit, or
        a bad ``intervals`` or ``transcription``.

    Examples
    --------
    >>> ds = optimal([20.0], [0.5], intervals=40, progress=False)
    >>> bool(ds.solved.item()), round(float(ds.min_time.item()), 1)
    (True, 1.1)
    """
    from pendulum.optimal import TRANSCRIPTIONS

    u_values = _limits(u_max, "u_max", "N")
    if np.isinf(u_values).any():
        raise InputError("u_max: the least-time problem needs a finite force limit in every cell (inf given)")
    x_values = _limits(x_max, "x_max", "m")
    settings = check_settings(settings)
    for name in ("u_max", "x_max"):
        if getattr(settings, name) is not None:
            raise InputError(
                f"settings.{name}: optimal sweeps the limits itself; leave RunSettings.{name} None and give "
                f"them to optimal"
            )
    if isinstance(intervals, bool) or not isinstance(intervals, (int, np.integer)) or not 2 <= intervals <= 5000:
        raise InputError(f"intervals must be an integer from 2 to 5000, got {intervals!r}")
    if transcription not in TRANSCRIPTIONS:
        raise InputError(f"transcription must be one of {', '.join(map(repr, TRANSCRIPTIONS))}, got {transcription!r}")
    if executor is not None and not isinstance(executor, Executor):
        raise InputTypeError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    tracks = [float(x) for x in x_values]
    args = (tracks, int(intervals), transcription, settings.params, settings.t_final)
    bar = _progress_bar(u_values.size * len(tracks), progress, "optimal")
    try:
        if executor is None:
            rows = []
            for u in u_values:
                rows.append(_solve_row(float(u), *args))
                bar.update(len(tracks))
        else:
            timeout = check_chunk_timeout(CELL_TIMEOUT * len(tracks) if chunk_timeout is None else chunk_timeout)
            futures = [executor.submit(_solve_row, float(u), *args) for u in u_values]
            try:
                _wait_all(futures, [len(tracks)] * len(futures), bar, timeout, _watch(executor))
            finally:
                for future in futures:
                    future.cancel()
            rows = [future.result() for future in futures]
    finally:
        bar.close()
    results = [cell for row in rows for cell in row]
    return _dataset(settings, u_values, x_values, results, int(intervals), transcription)


def _dataset(settings, u_values, x_values, results, intervals, transcription):
    import xarray as xr

    owner = settings.plant
    coordinates = coordinate_attrs(owner)
    shape = (u_values.size, x_values.size)
    dataset = xr.Dataset(coords={"u_max": ("u_max", u_values), "x_max": ("x_max", x_values)})
    for name, (unit, long_name) in _VARIABLES.items():
        values = np.array([r[name] for r in results], dtype=bool if name == "solved" else float).reshape(shape)
        dataset[name] = (("u_max", "x_max"), values)
        if name == "peak_x" and not is_cartpole(owner):  # the plant's track coordinate, in its unit
            unit, long_name = track_unit(owner), f"largest |{owner.track}| of the optimal trajectory at its nodes"
        dataset[name].attrs = {"units": unit, "long_name": long_name}
    for name in ("u_max", "x_max"):
        units, long_name = coordinates[name]
        dataset[name].attrs = {"units": units, "long_name": long_name}
    attrs = settings_attrs(
        settings, study="optimal", intervals=intervals, transcription=transcription,
        objective="time", start="hanging at rest (the plant's 'down')", target="upright at rest",
        t_max=settings.t_final, t_guesses=np.array(T_GUESSES, dtype=float),
        success_definition="IPOPT solved the least-time problem (a local optimum) within t_max",
    )  # fmt: skip
    for name in ("controller", "gains", "integrator", "rtol", "atol", "output_dt", "tolerance", "x_max_applied_by",
                 "final_error_definition"):  # fmt: skip
        attrs.pop(name, None)  # no run is simulated: these describe nothing here
    attrs["u_max"], attrs["x_max"] = u_values, x_values
    dataset.attrs = attrs
    return dataset


def add_optimal_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study optimal``."""
    parser.add_argument("--u-max", default="5,10,20,40,80", help="force limits, N (default: %(default)s)")
    parser.add_argument("--x-max", default="0.25,0.5,1,2,inf", help="track half-lengths, m (default: %(default)s)")
    parser.add_argument(
        "--intervals", type=int, default=DEFAULT_INTERVALS, help="transcription intervals (default: %(default)s)"
    )
    parser.add_argument(
        "--transcription", default="radau", help="radau, legendre or multiple-shooting (default: %(default)s)"
    )


def optimal_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`optimal` from ``pendulum study optimal``'s options, checked."""
    from pendulum.optimal import TRANSCRIPTIONS

    if args.controller not in (None, "unified"):  # (the cart-pole's default, which it always accepted)
        raise InputError("--controller: the optimal study simulates no controller; leave it out")
    u_max = parse_limit_list(args.u_max, "--u-max", "N")
    if any(math.isinf(u) for u in u_max):
        raise InputError("--u-max: the least-time problem needs finite force limits (inf given)")
    x_max = parse_limit_list(args.x_max, "--x-max", "m")
    if not 2 <= args.intervals <= 5000:
        raise InputError(f"--intervals must be from 2 to 5000, got {args.intervals}")
    if args.transcription not in TRANSCRIPTIONS:
        raise InputError(f"--transcription must be one of {', '.join(TRANSCRIPTIONS)}, got {args.transcription!r}")
    return {"u_max": u_max, "x_max": x_max, "intervals": args.intervals, "transcription": args.transcription,
            "settings": settings}  # fmt: skip


def optimal_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables every :func:`optimal` Dataset holds, and their dims."""
    return {name: ("u_max", "x_max") for name in _VARIABLES}


def optimal_report(dataset) -> dict:
    """What ``pendulum study optimal --json`` adds to the summary: the least times over (u_max, x_max)."""
    return {
        "min_time": [[None if math.isnan(v) else v for v in row] for row in dataset.min_time.values.tolist()],
        "solved": dataset.solved.values.tolist(),
    }
