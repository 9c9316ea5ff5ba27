"""Robustness: the controller's gains fixed while the plant varies; local conditions against simulated swing-up.

For each plant two verdicts are recorded:

``admissible``
    The paper's local conditions (Section III-C) at that plant, exactly:
    :func:`pendulum.is_admissible` (Routh-Hurwitz on the emitted characteristic
    coefficients: upright stable, hanging unstable).  For a controller without
    an emitted analysis, from the eigenvalues of the linearisation
    (:func:`pendulum.eigenvalues`): all upright ones in Re < 0 and a hanging one
    in Re > 0 (attrs ``admissible_method`` says which).
``success``
    The swing-up from ``x0`` (default the paper's case 1, ``[0.01, pi, 0, 0]``;
    ``[0, pi, 0, 0]`` is an equilibrium of law (9)) ends "converged".

The plant's inertia follows the rod, ``J = m l^2 / 3``, unless ``J`` is varied
or ``rod_inertia=False`` (then ``settings.params.J`` is kept).

On another plant (``settings.params = pendulum.plant(name).Params()``) the varied parameters are its own,
by name (:func:`pendulum.studies._plants.variable_params`: every one but gravity); by default its masses
and lengths (units kg and m: ``m_p, l_p, L_r`` on the Furuta pendulum, as ``M, m, l`` on the cart-pole),
with its other parameters (the inertias among them) kept at ``settings.params``: the rod rule is the
cart-pole's.  The default start is the same rule as case 1's: hanging at rest, the track coordinate 0.01
off (:func:`pendulum.studies._plants.hanging_start`).  For a controller without an emitted analysis
``admissible`` is read from the eigenvalues of the closed loop's Jacobian at the plant's upright and
hanging states (the track coordinate at ``x_ref``).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from pendulum.errors import InputError, InputTypeError
from pendulum.model import Plant
from pendulum.studies._basin import (
    _shape,
    add_sample_options,
    grid_dataset,
    sample_arguments,
    sample_dataset,
    state_vector,
)
from pendulum.studies._options import (
    add_limit_options,
    check_runs_option,
    parse_grid,
    parse_names,
    with_limit_options,
)
from pendulum.studies._plants import (
    PAPER_START,
    VARIABLE_PARAMS,
    default_vary,
    hanging_start,
    is_cartpole,
    variable_params,
)
from pendulum.studies._runs import (
    RUN_VARIABLES,
    Group,
    RunSettings,
    check_runs,
    check_settings,
    count,
    run_groups,
)

__all__ = [
    "PAPER_START",
    "VARIABLE_PARAMS",
    "add_robustness_monte_carlo_options",
    "add_robustness_options",
    "check_spread",
    "check_vary",
    "robustness",
    "robustness_arguments",
    "robustness_monte_carlo",
    "robustness_monte_carlo_arguments",
    "robustness_monte_carlo_variables",
    "robustness_variables",
]


def admissible_plants(settings: RunSettings, plants: np.ndarray) -> np.ndarray:
    """(B,) whether the controller's gains are admissible at each plant row ``[M, m, l, g, beta, J]`` (another
    plant's rows: its parameters in order).

    Examples
    --------
    >>> import numpy as np
    >>> admissible_plants(RunSettings(), np.array([[1.0, 1.0, 0.3, 9.81, 1e-4, 0.03]])).tolist()
    [True]
    """
    from pendulum.stability import eigenvalues, is_admissible

    controller = settings.controller
    owner = settings.plant
    names = tuple(p.name for p in owner.parameters)
    # a law without an emitted analysis: the Jacobian at the rest states themselves (any controller has one)
    up, down = _rest_states(owner, controller.x_ref)
    out = np.empty(plants.shape[0], dtype=bool)
    for i, row in enumerate(plants):
        params = type(settings.params)(**dict(zip(names, row.tolist(), strict=True)))
        if controller.emitted is not None:
            out[i] = bool(is_admissible(params=params, controller=controller))
        else:
            upright = eigenvalues(up, params=params, controller=controller)
            hanging = eigenvalues(down, params=params, controller=controller)
            out[i] = bool(upright.real.max() < 0 and hanging.real.max() > 0)
    return out


def _rest_states(owner: Plant, x_ref: float) -> tuple[np.ndarray, np.ndarray]:
    """The plant's upright and hanging states with its track coordinate at ``x_ref``."""
    states = []
    for name in (owner.upright, "down"):
        state = owner.equilibrium(name).copy()
        state[owner.roles.track] = x_ref
        states.append(state)
    return states[0], states[1]


def check_vary(vary, what: str = "vary", allowed: Sequence[str] = VARIABLE_PARAMS) -> tuple[str, ...]:
    """``vary`` as distinct names of ``allowed``, else InputError naming ``what``.

    Parameters
    ----------
    vary : sequence of str
        The varied plant parameters.
    what : str
        The argument's name, for the message (the command line passes ``"--vary"``).
    allowed : sequence of str
        The parameters that may vary (default the cart-pole's, :data:`VARIABLE_PARAMS`; another plant's:
        :func:`pendulum.studies._plants.variable_params`).

    Returns
    -------
    tuple of str

    Raises
    ------
    InputError
        For an empty sequence, an unknown or a repeated name.

    Examples
    --------
    >>> check_vary(["M", "l"])
    ('M', 'l')
    >>> check_vary(["M", "q"], "--vary")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --vary: unknown parameter 'q'; expected some of M, m, l, beta, J
    """
    if isinstance(vary, str) or not isinstance(vary, Sequence) or not vary:
        raise InputError(f"{what} must be a non-empty sequence of names of {', '.join(allowed)}, got {vary!r}")
    for name in vary:
        if name not in allowed:
            raise InputError(f"{what}: unknown parameter {name!r}; expected some of {', '.join(allowed)}")
    if len(set(vary)) != len(vary):
        raise InputError(f"{what}: a parameter is given twice in {list(vary)!r}")
    return tuple(str(v) for v in vary)


def check_spread(spread, what: str = "spread") -> float:
    """``spread`` as a fraction in [0, 1), else InputTypeError or InputError naming ``what``.

    Parameters
    ----------
    spread : float
        The +- fraction of the nominal plant.
    what : str
        The argument's name, for the message (the command line passes ``"--spread"``).

    Returns
    -------
    float

    Raises
    ------
    InputTypeError
        If ``spread`` is not a number.
    InputError
        If it is outside [0, 1).

    Examples
    --------
    >>> check_spread(0.5)
    0.5
    """
    if isinstance(spread, bool) or not isinstance(spread, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"{what} must be a number, got {type(spread).__name__}")
    spread = float(spread)
    if not 0 <= spread < 1:
        raise InputError(f"{what} must be a fraction in [0, 1) (0.5 is +-50 %), got {spread!r}")
    return spread


def check_rod_inertia(rod_inertia, owner: Plant) -> bool:
    """``rod_inertia`` as a bool (None: True on the cart-pole, False on another plant), else an InputTypeError;
    an InputError for True on a plant without the cart-pole's rod rule."""
    if rod_inertia is None:
        return is_cartpole(owner)
    if not isinstance(rod_inertia, (bool, np.bool_)):
        raise InputTypeError(f"rod_inertia must be True or False (None: the plant's default), got {rod_inertia!r}")
    if rod_inertia and not is_cartpole(owner):
        raise InputError(
            f"rod_inertia: the rod rule J = m l^2/3 is the cart-pole's; the {owner.name!r} plant keeps its inertias "
            "at settings.params (vary them by name) -- leave rod_inertia None or False"
        )
    return bool(rod_inertia)


def _plant_rows(params, owner: Plant, varied: dict[str, np.ndarray], rod_inertia: bool) -> np.ndarray:
    """(B, p) plants of ``owner``: ``params`` with the varied columns, and (the cart-pole's rule) J = m l^2/3
    where ``rod_inertia`` says so."""
    names = tuple(p.name for p in owner.parameters)
    size = next(iter(varied.values())).size
    rows = np.tile(params.vector(), (size, 1))
    for name, values in varied.items():
        rows[:, names.index(name)] = values
    if rod_inertia and "J" not in varied:
        rows[:, names.index("J")] = rows[:, names.index("m")] * rows[:, names.index("l")] ** 2 / 3
    return rows


def _disagreements(values: dict, coords: dict[str, np.ndarray]) -> dict:
    """attrs: both rates, and the plants where the local conditions and the swing-up disagree (JSON lists)."""
    admissible, success = values["admissible"], values["success"]
    n = admissible.size

    def plants(mask):
        return json.dumps([[float(coords[name][i]) for name in coords] for i in np.flatnonzero(mask)])

    return {
        "admissible_rate": float(np.count_nonzero(admissible) / n),
        "admissible_but_fails": int(np.count_nonzero(admissible & ~success)),
        "succeeds_not_admissible": int(np.count_nonzero(success & ~admissible)),
        "admissible_but_fails_plants": plants(admissible & ~success),
        "succeeds_not_admissible_plants": plants(success & ~admissible),
        "plant_columns": json.dumps(list(coords)),
    }


def robustness(
    shape: int | Sequence[int] | None = None,
    *,
    spread: float = 0.5,
    vary: Sequence[str] | None = None,
    x0: Sequence[float] | None = None,
    rod_inertia: bool | None = None,
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """Fixed gains, varied plant: local admissibility and simulated swing-up on a grid of plants.

    Parameters
    ----------
    shape : int or sequence of int, optional
        Grid points per varied parameter (an int: the same for each).  Default
        21 per parameter (21 x 21 x 21 for M, m, l), fewer where that makes more
        than 21^3 runs (:func:`default_points`: 4 per parameter for the six
        masses and lengths of the double cart-pole).
    spread : float
        Each varied parameter runs over ``nominal * (1 - spread) .. nominal *
        (1 + spread)`` (default 0.5: +-50 %), in [0, 1).
    vary : sequence of str, optional
        The varied parameters, some of :data:`VARIABLE_PARAMS` (default M, m, l);
        another plant's by name, any but gravity (default its masses and
        lengths, :func:`pendulum.studies._plants.default_vary`).
    x0 : sequence of float, optional
        The start of every swing-up (default :data:`PAPER_START`; another
        plant's: hanging, its track coordinate 0.01 off).
    rod_inertia : bool, optional
        Unless ``J`` is varied: J = m l^2/3 of each plant (True, the paper's
        rod; the default on the cart-pole) or ``settings.params.J`` throughout
        (False).  Another plant keeps its inertias (None or False).
    settings : RunSettings
        As for :func:`pendulum.studies.basin`; ``settings.params`` is the
        nominal plant, and ``settings.controller`` holds the fixed gains.
    executor, chunk_timeout, progress
        As for :func:`pendulum.studies.basin`.

    Returns
    -------
    xarray.Dataset
        Coordinates the varied parameters; per-run variables and
        ``admissible`` (bool); attrs ``study = "robustness"``,
        ``success_rate``, ``admissible_rate``, the counts
        ``admissible_but_fails`` and ``succeeds_not_admissible``, and those
        plants as JSON lists of rows ordered as ``plant_columns``.

    Raises
    ------
    InputError
        For a bad shape, spread, parameter name or start, or a grid beyond
        :data:`~pendulum.studies.MAX_STUDY_RUNS`; an
        :class:`~pendulum.errors.InputTypeError` for a wrong type of
        ``spread``, ``settings`` or ``executor``.

    Examples
    --------
    >>> ds = robustness(2, vary=("M", "l"), spread=0.2, settings=RunSettings(t_final=20.0), progress=False)
    >>> ds.success.dims, ds.attrs["admissible_rate"], ds.attrs["success_rate"]
    (('M', 'l'), 1.0, 1.0)
    """
    settings = check_settings(settings)
    owner = settings.plant
    vary = check_vary(default_vary(owner) if vary is None else vary, allowed=variable_params(owner))
    spread = check_spread(spread)
    shape = _shape(default_points(len(vary)) if shape is None else shape, len(vary))
    start = _start(x0, owner)
    rod_inertia = check_rod_inertia(rod_inertia, owner)
    nominal = settings.params
    axes = {
        name: getattr(nominal, name) * np.linspace(1 - spread, 1 + spread, n)
        for name, n in zip(vary, shape, strict=True)
    }
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    varied = {name: grid.ravel() for name, grid in zip(vary, mesh, strict=True)}
    plants = _plant_rows(nominal, owner, varied, rod_inertia)
    group = Group(settings, np.tile(start, (plants.shape[0], 1)), plants, admissible=admissible_plants)
    values = run_groups([group], executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="robustness")
    return grid_dataset(
        "robustness", settings, axes, values,
        **_disagreements(values, varied), **_common_attrs(vary, spread, start, rod_inertia, settings),
        grid=json.dumps(list(shape)), seed="none",
    )  # fmt: skip


#: Most runs of the default grid of :func:`robustness` (21 per parameter for three parameters).
DEFAULT_GRID_RUNS = 21**3


def default_points(dims: int) -> int:
    """Grid points per parameter of the default robustness grid: 21, fewer where 21**dims exceeds 21**3 runs.

    Examples
    --------
    >>> default_points(3), default_points(6)
    (21, 4)
    """
    points = 21
    while points > 2 and points**dims > DEFAULT_GRID_RUNS:
        points -= 1
    return points


def _start(x0, owner: Plant) -> np.ndarray:
    """The swing-up start: ``x0`` checked against the plant's state, or its default (case 1's rule)."""
    if x0 is None:
        return hanging_start(owner)
    return state_vector(x0, "x0", owner.state_names)


def _add_plant_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--spread", type=float, default=0.5, help="+- fraction of nominal (default: 0.5)")
    parser.add_argument(
        "--vary", help="varied parameters, of M,m,l,beta,J (default M,m,l); with --plant, of its parameters but g "
        "(default: its masses and lengths)",
    )  # fmt: skip
    add_limit_options(parser)


def _plant_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    owner = settings.plant
    text = ",".join(default_vary(owner)) if args.vary is None else args.vary
    return {
        "spread": check_spread(args.spread, "--spread"),
        "vary": check_vary(parse_names(text), "--vary", variable_params(owner)),
        "settings": with_limit_options(args, settings),
    }


def add_robustness_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study robustness``."""
    parser.add_argument(
        "--grid", help="points per varied parameter, N or NxMxK (default 21; fewer beyond three parameters)"
    )
    _add_plant_options(parser)


def robustness_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`robustness` from ``pendulum study robustness``'s options, checked."""
    arguments = _plant_arguments(args, settings)
    dims = len(arguments["vary"])
    shape = parse_grid(args.grid, dims, (default_points(dims),) * dims)
    check_runs_option(math.prod(shape), "--grid")
    return {"shape": shape, **arguments}


def robustness_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables every :func:`robustness` Dataset holds, and their dims (the ``vary`` of its attrs)."""
    dims = tuple(json.loads(attrs["vary"]))
    return {name: dims for name in (*RUN_VARIABLES, "admissible")}


def _common_attrs(vary, spread, start, rod_inertia, settings) -> dict:
    controller = settings.controller
    return {
        "vary": json.dumps(list(vary)),
        "spread": spread,
        "x0": np.asarray(start, dtype=float),
        "rod_inertia": int(rod_inertia),
        "admissible_method": "pendulum.is_admissible (Routh-Hurwitz on the emitted coefficients)"
        if controller.emitted is not None
        else "eigenvalues of the linearisation (upright all Re < 0, hanging some Re > 0)",
    }


def robustness_monte_carlo(
    n: int,
    *,
    spread: float = 0.5,
    vary: Sequence[str] | None = None,
    seed: int = 0,
    x0: Sequence[float] | None = None,
    rod_inertia: bool | None = None,
    settings: RunSettings = RunSettings(),
    executor: Executor | None = None,
    chunk_timeout: float | None = None,
    progress: bool = True,
):
    """:func:`robustness` on ``n`` plants drawn uniformly from the box of ``spread`` around the nominal plant.

    Parameters
    ----------
    n : int
        Number of plants (>= 1).
    seed : int
        Seed of ``numpy.random.default_rng``.
    spread, vary, x0, rod_inertia, settings, executor, chunk_timeout, progress
        As for :func:`robustness`.

    Returns
    -------
    xarray.Dataset
        Dimension ``sample`` with the varied parameters as coordinates along
        it; variables and attrs as for :func:`robustness` (with the 95 %
        Wilson interval of the success rate), ``study = "robustness_monte_carlo"``.

    Raises
    ------
    InputError
        As for :func:`robustness`, and for ``n < 1``.

    Examples
    --------
    >>> ds = robustness_monte_carlo(4, spread=0.1, seed=3, settings=RunSettings(t_final=20.0), progress=False)
    >>> ds.sizes["sample"], ds.attrs["admissible_rate"]
    (4, 1.0)
    """
    n = count("n", n)
    check_runs(n, "n")
    seed = count("seed", seed, minimum=0)
    settings = check_settings(settings)
    owner = settings.plant
    vary = check_vary(default_vary(owner) if vary is None else vary, allowed=variable_params(owner))
    spread = check_spread(spread)
    start = _start(x0, owner)
    rod_inertia = check_rod_inertia(rod_inertia, owner)
    rng = np.random.default_rng(seed)
    factors = rng.uniform(1 - spread, 1 + spread, size=(n, len(vary)))
    varied = {name: getattr(settings.params, name) * factors[:, k] for k, name in enumerate(vary)}
    plants = _plant_rows(settings.params, owner, varied, rod_inertia)
    group = Group(settings, np.tile(start, (n, 1)), plants, admissible=admissible_plants)
    values = run_groups(
        [group], executor=executor, chunk_timeout=chunk_timeout, progress=progress, desc="robustness (Monte Carlo)"
    )
    return sample_dataset(
        "robustness_monte_carlo", settings, varied, values,
        **_disagreements(values, varied), **_common_attrs(vary, spread, start, rod_inertia, settings),
        grid=json.dumps([n]), seed=seed,
    )  # fmt: skip


def add_robustness_monte_carlo_options(parser: argparse.ArgumentParser) -> None:
    """The options of ``pendulum study robustness-monte-carlo``."""
    add_sample_options(parser, "plants of the box")
    _add_plant_options(parser)


def robustness_monte_carlo_arguments(args: argparse.Namespace, settings: RunSettings) -> dict:
    """The keyword arguments of :func:`robustness_monte_carlo` from its command's options, checked."""
    return {**sample_arguments(args), **_plant_arguments(args, settings)}


def robustness_monte_carlo_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables every :func:`robustness_monte_carlo` Dataset holds, over ``sample``."""
    return {name: ("sample",) for name in (*RUN_VARIABLES, "admissible")}
