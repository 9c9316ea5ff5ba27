"""Basins of attraction of the upright equilibrium: a grid over a plane of initial states, or Monte Carlo in a box.

Every run starts at ``base_state`` with two of its components swept
(default: ``theta0`` over [-pi, pi] and ``thetadot0`` over [-10, 10] rad/s,
``x0 = xdot0 = 0``) and is judged by the common rules of
:mod:`pendulum.studies._runs` (success: "converged" at ``t_final`` and never off
the track).  Note that theta0 = +-pi, thetadot0 = 0 with ``x0 = xdot0 = 0`` is
the hanging *equilibrium* of law (9) (zero force, so it never moves): the
paper's case 1 starts at ``x0 = 0.01`` for that reason.

On another plant (``RunSettings(params=pendulum.plant(name).Params(), controller=...)``) the coordinates
are ``<state name>0`` (``phi0, theta0, phidot0, thetadot0`` on the Furuta pendulum), the default plane is
its first pendulum angle and that angle's rate, the base state its upright equilibrium, and the default
ranges follow :mod:`pendulum.studies._plants` (a pendulum angle over [-pi, pi], its rate over [-10, 10]
rad/s, the track coordinate and its rate as the cart's).

Each study's command-line options (``add_*_options``, ``*_arguments``) and the
variables its Dataset holds (``*_variables``, checked by :func:`~pendulum.studies.load`)
are written beside it; its entry in :mod:`pendulum.studies._registry` names them.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum.errors import InputError, InputTypeError
from pendulum.studies._options import (
    add_limit_options,
    check_runs_option,
    check_samples,
    parse_grid,
    parse_names,
    with_limit_options,
)
from pendulum.studies._plants import (
    DEFAULT_BOX,
    PLANE_RANGES,
    default_box,
    default_plane,
    plane_ranges,
    state_coords,
    upright_state,
)
from pendulum.studies._runs import (
    RUN_VARIABLES,
    STATE_COORDS,
    Group,
    RunSettings,
    add_run_variables,
    check_runs,
    check_settings,
    count,
    run_groups,
    settings_attrs,
    state_rows,
    wilson_interval,
)

__all__ = [
    "DEFAULT_BOX",
    "PLANE_RANGES",
    "add_basin_monte_carlo_options",
    "add_basin_options",
    "basin",
    "basin_arguments",
    "basin_monte_carlo",
    "basin_monte_carlo_arguments",
    "basin_variables",
    "check_plane",
    "check_ranges",
    "sample_variables",
]


def check_plane(plane, name: str = "plane", coords: Sequence[str] = STATE_COORDS) -> tuple[str, str]:
    """``plane`` as two distinct names of initial-state coordinates, else InputError naming the bad one.

    Parameters
    ----------
    plane : sequence of str
        Two of ``coords``.
    name : str
        The argument's name, for the message (the command line passes ``"--plane"``).
    coords : sequence of str
        The plant's initial-state coordinates (default the cart-pole's ``x0, theta0, xdot0, thetadot0``).

    Returns
    -------
    (str, str)

    Raises
    ------
    InputError
        For an unknown or repeated name, or not exactly two.

    Examples
    --------
    >>> check_plane(["x0", "theta0"])
    ('x0', 'theta0')
    >>> check_plane(("theta", "thetadot0"))
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: plane: unknown coordinate 'theta'; expected two of x0, theta0, xdot0, thetadot0
    """
    if isinstance(plane, str) or not isinstance(plane, Sequence) or len(plane) != 2:
        raise InputError(f"{name} must be two names of {', '.join(coords)}, got {plane!r}")
    for coordinate in plane:
        if coordinate not in coords:
            raise InputError(f"{name}: unknown coordinate {coordinate!r}; expected two of {', '.join(coords)}")
    if plane[0] == plane[1]:
        raise InputError(f"{name}: give two different coordinates, got {plane[0]!r} twice")
    return (str(plane[0]), str(plane[1]))


def check_ranges(
    ranges: Mapping[str, Sequence[float]] | None,
    names: Sequence[str],
    defaults: Mapping[str, tuple[float, float]],
    what: str = "ranges",
) -> dict[str, tuple[float, float]]:
    """The (low, high) range of each of ``names``: from ``ranges`` where given, else ``defaults``.

    Raises InputError naming ``what`` (the argument) for a name not among
    ``names``, a range that is not two finite numbers, or ``low >= high``
    (swapped ends).

    Examples
    --------
    >>> check_ranges({"theta0": (-1, 1)}, ["theta0"], PLANE_RANGES)
    {'theta0': (-1.0, 1.0)}
    >>> check_ranges({"theta0": (1, -1)}, ["theta0"], PLANE_RANGES)
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: ranges['theta0']: low must be below high, got (1.0, -1.0) (swapped?)
    """
    if ranges is not None and not isinstance(ranges, Mapping):
        raise InputTypeError(f"{what} must be a mapping {{name: (low, high)}}, got {type(ranges).__name__}")
    ranges = {} if ranges is None else dict(ranges)
    for name in ranges:
        if name not in names:
            raise InputError(f"{what}: {name!r} is not swept here; expected some of {', '.join(names)}")
    out = {}
    for name in names:
        value = ranges.get(name, defaults[name])
        try:
            low, high = (float(v) for v in value)
        except (TypeError, ValueError):
            raise InputError(f"{what}[{name!r}] must be two numbers (low, high), got {value!r}") from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise InputError(f"{what}[{name!r}] must be finite, got {(low, high)!r}")
        if low >= high:
            raise InputError(f"{what}[{name!r}]: low must be below high, got {(low, high)!r} (swapped?)")
        out[name] = (low, high)
    return out


def _shape(shape, dims: int, what: str = "shape") -> tuple[int, ...]:
    """A grid shape: an int (every axis) or ``dims`` ints, each >= 1."""
    if isinstance(shape, (int, np.integer)) and not isinstance(shape, bool):
        shape = (shape,) * dims
    if isinstance(shape, str) or not isinstance(shape, Sequence) or len(shape) != dims:
        raise InputError(f"{what} must be an integer or {dims} integers, got {shape!r}")
    sizes = tuple(count(f"{what}[{k}]", n) for k, n in enumerate(shape))
    check_runs(math.prod(sizes), what)
    return sizes


def state_vector(value, name: str, names: Sequence[str] = ("x", "theta", "xdot", "thetadot")) -> np.ndarray:
    """``value`` as one finite number per state of ``names`` (default the cart-pole's ``[x, theta, xdot,
    thetadot]``), else InputError naming ``name``."""
    try:
        state = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        state = None
    if state is None or state.shape != (len(names),) or not np.isfinite(state).all():
        raise InputError(f"{name} must be {len(names)} finite numbers [{', '.join(names)}], got {value!r}")
    return state


def basin(
    shape: int | Sequence[int] = (201, 201),
    *,
    plane: Sequence[str] | None = None,
    ranges: Mapping[str, Sequence[float]] | None = None,
    base_state: Sequence[float] | None = None,
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """The basin of attraction of upright on a grid over a plane of initial states.

    Parameters
    ----------
    shape : int or (int, int)
        Grid points along ``plane[0]`` and ``plane[1]`` (default 201 x 201).
    plane : (str, str), optional
        The two swept initial-state coordinates, of ``x0, theta0, xdot0,
        thetadot0`` (m, rad, m/s, rad/s); another plant's ``<state name>0``.
        Default: the first pendulum angle and its rate (``theta0, thetadot0``).
    ranges : mapping, optional
        ``{name: (low, high)}`` of the swept coordinates (default
        :data:`PLANE_RANGES`; another plant's from the same rule, see
        :mod:`pendulum.studies._plants`), both ends included.
    base_state : sequence of float, optional
        The initial state's components that are not swept (default: the
        plant's upright equilibrium, zeros).
    settings : RunSettings
        How every run is simulated and judged: horizon, plant, controller
        (default law (9) with the paper's gains, x_ref = 0, on the cart-pole;
        another plant's params with a controller of that plant), tolerances,
        method, force and track limit, chunk size (see
        :class:`~pendulum.studies.RunSettings`).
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
    InputError
        For a bad shape, plane, range, base state or chunk_timeout, or a grid
        beyond :data:`~pendulum.studies.MAX_STUDY_RUNS`; an
        :class:`~pendulum.errors.InputTypeError` if ``settings`` or ``executor``
        has the wrong type.
    ClusterError
        If ``executor`` gives no result within ``chunk_timeout``, or its dask
        scheduler or all of its workers are lost.

    Examples
    --------
    >>> ds = basin((3, 3), settings=RunSettings(t_final=20.0), progress=False)
    >>> ds.success.dims, int(ds.success.sum())
    (('theta0', 'thetadot0'), 9)
    >>> ds.status.sel(theta0=0.0, thetadot0=0.0).item()
    'converged'

    On the Furuta pendulum, balanced by its LQR:

    >>> import pendulum
    >>> furuta = pendulum.plant("furuta").Params()
    >>> settings = RunSettings(t_final=5.0, params=furuta, controller=pendulum.LQR(params=furuta))
    >>> ds = basin((3, 3), ranges={"theta0": (-0.2, 0.2), "thetadot0": (-1, 1)}, settings=settings, progress=False)
    >>> ds.success.dims, ds.attrs["plant_name"], int(ds.success.sum())
    (('theta0', 'thetadot0'), 'furuta', 9)
    """
    settings = check_settings(settings)
    owner = settings.plant
    coords = state_coords(owner)
    plane = check_plane(default_plane(owner) if plane is None else plane, coords=coords)
    shape = _shape(shape, 2)
    ranges = check_ranges(ranges, plane, plane_ranges(owner))
    base = upright_state(owner) if base_state is None else state_vector(base_state, "base_state", owner.state_names)
    axes = {name: np.linspace(*ranges[name], n) for name, n in zip(plane, shape, strict=True)}
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    x0 = state_rows(base, {name: grid.ravel() for name, grid in zip(plane, mesh, strict=True)}, coords)
    values = run_groups(
        [Group(settings, x0)], executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="basin"
    )
    return grid_dataset(
        "basin", settings, axes, values,
        plane=json.dumps(list(plane)), base_state=base, grid=json.dumps(list(shape)),
        ranges=json.dumps(ranges), seed="none",
    )  # fmt: skip


def add_basin_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study basin``."""
    parser.add_argument("--grid", help="grid points, NxM (default 201x201)")
    parser.add_argument(
        "--plane", help="two of x0,theta0,xdot0,thetadot0 (default theta0,thetadot0); with --plant, of its state "
        "names followed by 0 (default: its first pendulum angle and that angle's rate)",
    )  # fmt: skip
    add_limit_options(parser)


def basin_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`basin` from ``pendulum study basin``'s options, checked."""
    owner = settings.plant
    text = ",".join(default_plane(owner)) if args.plane is None else args.plane
    plane = check_plane(parse_names(text), "--plane", state_coords(owner))
    shape = parse_grid(args.grid, 2, (201, 201))
    check_runs_option(math.prod(shape), "--grid")
    return {"shape": shape, "plane": plane, "settings": with_limit_options(args, settings)}


def basin_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables every :func:`basin` Dataset holds, and their dims (the ``plane`` of its attrs)."""
    return {name: tuple(json.loads(attrs["plane"])) for name in RUN_VARIABLES}


def grid_dataset(study: str, settings: RunSettings, axes: dict[str, np.ndarray], values: dict, **extra):
    """A study Dataset on the grid ``axes`` (dims in order) with the per-run ``values`` and summary attrs."""
    import xarray as xr

    shape = tuple(a.size for a in axes.values())
    dataset = xr.Dataset(coords={name: (name, a) for name, a in axes.items()})
    add_run_variables(dataset, values, tuple(axes), shape, settings.plant)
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
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """The success rate from initial states drawn uniformly from a box of states, with its 95 % Wilson interval.

    Parameters
    ----------
    n : int
        Number of samples (>= 1).
    box : mapping, optional
        ``{name: (low, high)}`` for some of ``x0, theta0, xdot0, thetadot0``
        (another plant's ``<state name>0``); the others from
        :data:`DEFAULT_BOX` (another plant's from the same rule, see
        :mod:`pendulum.studies._plants`).
    seed : int
        Seed of ``numpy.random.default_rng`` (the samples depend on it only).
    settings, executor, chunk_timeout, progress
        As for :func:`basin`.

    Returns
    -------
    xarray.Dataset
        Dimension ``sample``, the sampled states as coordinates ``x0 ...
        thetadot0`` (the plant's) along it, the per-run variables; attrs ``study =
        "basin_monte_carlo"``, ``success_rate``, ``success_ci_low``,
        ``success_ci_high`` (Wilson, 95 %), ``box``, ``seed``.

    Raises
    ------
    InputError
        As for :func:`basin`; also for ``n < 1`` or a bad box.

    Examples
    --------
    >>> ds = basin_monte_carlo(8, box={"theta0": (-0.3, 0.3)}, seed=1, settings=RunSettings(t_final=20.0),
    ...                        progress=False)
    >>> ds.sizes["sample"], ds.attrs["success_rate"], ds.attrs["success_ci_low"] > 0.6
    (8, 1.0, True)
    """
    n = count("n", n)
    check_runs(n, "n")
    seed = count("seed", seed, minimum=0)
    settings = check_settings(settings)
    owner = settings.plant
    coords = state_coords(owner)
    box = check_ranges(box, coords, default_box(owner), "box")
    rng = np.random.default_rng(seed)
    low = np.array([box[name][0] for name in coords])
    high = np.array([box[name][1] for name in coords])
    x0 = rng.uniform(low, high, size=(n, len(coords)))
    values = run_groups(
        [Group(settings, x0)],
        executor=executor,
        chunk_timeout=chunk_timeout,
        progress=progress,
        desc="basin (Monte Carlo)",
    )
    return sample_dataset(
        "basin_monte_carlo", settings, {name: x0[:, k] for k, name in enumerate(coords)}, values,
        box=json.dumps(box), seed=seed, grid=json.dumps([n]),
    )  # fmt: skip


def add_sample_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``-n/--samples`` and ``--seed`` of a Monte-Carlo study of ``what``."""
    parser.add_argument(
        "-n", "--samples", type=int, default=10_000, metavar="N", help=f"{what} to sample (default: %(default)s)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the samples (default: %(default)s)")


def sample_arguments(args: argparse.Namespace) -> dict:
    """``n`` and ``seed`` from the options of :func:`add_sample_options`, checked."""
    if args.seed < 0:
        raise InputError(f"--seed must be a non-negative integer, got {args.seed}")
    return {"n": check_samples(args.samples, "--samples"), "seed": args.seed}


def add_basin_monte_carlo_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study basin-monte-carlo``."""
    add_sample_options(parser, "initial states of the box")
    add_limit_options(parser)


def basin_monte_carlo_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`basin_monte_carlo` from its command's options, checked."""
    return {**sample_arguments(args), "settings": with_limit_options(args, settings)}


def sample_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The per-run variables of a Monte-Carlo study, over ``sample``."""
    return {name: ("sample",) for name in RUN_VARIABLES}


def sample_dataset(study: str, settings: RunSettings, samples: dict[str, np.ndarray], values: dict, **extra):
    """A study Dataset over the dimension ``sample`` with the sampled coordinates and per-run ``values``."""
    import xarray as xr

    n = next(iter(samples.values())).size
    coords = {"sample": ("sample", np.arange(n))}
    coords.update({name: ("sample", v) for name, v in samples.items()})
    dataset = xr.Dataset(coords=coords)
    add_run_variables(dataset, values, ("sample",), (n,), settings.plant)
    dataset.attrs = settings_attrs(settings, study=study, **summary_attrs(values), **extra)
    return dataset
