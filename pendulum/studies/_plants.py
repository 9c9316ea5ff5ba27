"""What a study reads from its plant: coordinate names and units, default planes, ranges, starts and parameters.

Every study runs on the plant of ``RunSettings.params`` (:func:`pendulum.model.plant_of`), and nothing in
:mod:`pendulum.studies` names a plant's symbols: the names and defaults below follow from the plant's
specification (:attr:`~pendulum.model.Plant.state_names`, :attr:`~pendulum.model.Plant.roles`,
:attr:`~pendulum.model.Plant.parameters`, :attr:`~pendulum.model.Plant.equilibria`) by one rule each, and
the rules give the cart-pole's constants (:data:`PLANE_RANGES`, :data:`DEFAULT_BOX`, :data:`PAPER_START`,
:data:`VARIABLE_PARAMS`, :data:`DEFAULT_VARY`) exactly, which tests/test_study_plants.py checks.

- initial-state coordinates: ``<state name>0`` (``x0, theta0, xdot0, thetadot0``; ``phi0, theta0, phidot0,
  thetadot0`` on the Furuta pendulum);
- default plane: the first pendulum angle and its rate;
- default ranges: a pendulum angle over [-pi, pi], its rate over [-10, 10] rad/s; the track coordinate (and
  any other coordinate that is no pendulum angle) and its rate as the cart-pole's cart;
- default start of a swing-up: the hanging equilibrium (``"down"``) with the track coordinate 0.01 off
  (the paper's case 1: hanging at rest is an equilibrium of law (9), which then never moves);
- varied parameters: every parameter but gravity (unit m/s^2); by default the masses and lengths (units
  kg and m).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from pendulum.errors import InputError
from pendulum.model import Params, Plant, plant, plant_of

__all__ = [
    "CARTPOLE_COORDINATE_ATTRS",
    "DEFAULT_BOX",
    "DEFAULT_VARY",
    "PAPER_START",
    "PLANE_RANGES",
    "VARIABLE_PARAMS",
    "coordinate_attrs",
    "default_box",
    "default_plane",
    "default_vary",
    "hanging_start",
    "is_cartpole",
    "plane_ranges",
    "run_units",
    "settings_plant",
    "state_coords",
    "track_unit",
    "upright_state",
    "variable_params",
]

#: Default range of each initial-state coordinate of the cart-pole when it is swept (m, rad, m/s, rad/s).
PLANE_RANGES: dict[str, tuple[float, float]] = {
    "x0": (-2.0, 2.0),
    "theta0": (-math.pi, math.pi),
    "xdot0": (-5.0, 5.0),
    "thetadot0": (-10.0, 10.0),
}

#: Default 4-D box of :func:`~pendulum.studies.basin_monte_carlo` on the cart-pole (m, rad, m/s, rad/s).
DEFAULT_BOX: dict[str, tuple[float, float]] = {
    "x0": (-1.0, 1.0),
    "theta0": (-math.pi, math.pi),
    "xdot0": (-2.0, 2.0),
    "thetadot0": (-10.0, 10.0),
}

#: The paper's case-1 start, [x, theta, xdot, thetadot]: hanging, the cart 1 cm off the command.
PAPER_START: tuple[float, float, float, float] = (0.01, math.pi, 0.0, 0.0)

#: Cart-pole parameters a robustness study may vary (every one but g).
VARIABLE_PARAMS: tuple[str, ...] = ("M", "m", "l", "beta", "J")

#: Cart-pole parameters a robustness study varies by default (the masses and the length).
DEFAULT_VARY: tuple[str, ...] = ("M", "m", "l")

#: The track offset of the default swing-up start, in the track coordinate's unit (case 1's x(0) = 0.01 m).
START_OFFSET = 0.01

# The cart-pole's ranges, by the role of a coordinate: the track's (a cart's) and a pendulum angle's.
_TRACK_RANGES = {"plane": (PLANE_RANGES["x0"], PLANE_RANGES["xdot0"]), "box": (DEFAULT_BOX["x0"], DEFAULT_BOX["xdot0"])}
_ANGLE_RANGES = {
    "plane": (PLANE_RANGES["theta0"], PLANE_RANGES["thetadot0"]),
    "box": (DEFAULT_BOX["theta0"], DEFAULT_BOX["thetadot0"]),
}

#: CF-style ``(units, long_name)`` of the coordinates a cart-pole study sweeps (xarray's plots label axes with them).
CARTPOLE_COORDINATE_ATTRS: dict[str, tuple[str, str]] = {
    "x0": ("m", "initial cart position"),
    "theta0": ("rad", "initial pendulum angle (0 upright)"),
    "xdot0": ("m/s", "initial cart velocity"),
    "thetadot0": ("rad/s", "initial angular velocity"),
    "M": ("kg", "cart mass"),
    "m": ("kg", "pendulum mass"),
    "l": ("m", "pivot to centre of mass"),
    "beta": ("N s/m", "cart friction coefficient"),
    "J": ("kg m2", "pendulum inertia about its centre of mass"),
    "u_max": ("N", "force limit"),
    "x_max": ("m", "track half-length"),
    "sample": ("1", "Monte Carlo sample"),
}

#: Unit of gravity: the environment, not the plant, so a robustness study does not vary it.
_GRAVITY_UNIT = "m/s^2"


def settings_plant(params: Params) -> Plant:
    """The plant whose parameters ``params`` are (the cart-pole for :class:`pendulum.Params`)."""
    return plant_of(params)


def is_cartpole(owner: Plant) -> bool:
    """Whether ``owner`` is the paper's cart-pole, whose studies keep their names, units and defaults."""
    return owner is plant("cartpole")


def state_coords(owner: Plant) -> tuple[str, ...]:
    """The initial-state coordinates of ``owner``, ``<state name>0`` in state order.

    Examples
    --------
    >>> import pendulum
    >>> state_coords(pendulum.plant("furuta"))
    ('phi0', 'theta0', 'phidot0', 'thetadot0')
    """
    return tuple(f"{name}0" for name in owner.state_names)


def track_unit(owner: Plant) -> str:
    """The unit of the plant's track coordinate: rad for an arm's angle (Furuta), m for a cart."""
    return "rad" if owner.track in owner.angles else "m"


def _is_angle(owner: Plant, index: int) -> bool:
    """Whether coordinate ``index`` (of q, not qdot) is a pendulum angle (an angle that is not the track)."""
    return index in owner.roles.angles


def _state_units(owner: Plant) -> tuple[str, ...]:
    n = owner.n_states // 2
    units = [("rad" if owner.state_names[i] in owner.angles else "m") for i in range(n)]
    return (*units, *(f"{unit}/s" for unit in units))


def _ranges(owner: Plant, kind: str) -> dict[str, tuple[float, float]]:
    n = owner.n_states // 2
    names = state_coords(owner)
    out = {}
    for i in range(n):
        position, rate = (_ANGLE_RANGES if _is_angle(owner, i) else _TRACK_RANGES)[kind]
        out[names[i]], out[names[i + n]] = position, rate
    return {name: out[name] for name in names}


def plane_ranges(owner: Plant) -> dict[str, tuple[float, float]]:
    """Default range of each initial-state coordinate of ``owner`` when a plane is swept (:data:`PLANE_RANGES`
    for the cart-pole).

    Examples
    --------
    >>> import pendulum
    >>> plane_ranges(pendulum.plant("cartpole")) == PLANE_RANGES
    True
    >>> plane_ranges(pendulum.plant("furuta"))["phi0"], plane_ranges(pendulum.plant("furuta"))["thetadot0"]
    ((-2.0, 2.0), (-10.0, 10.0))
    """
    return _ranges(owner, "plane")


def default_box(owner: Plant) -> dict[str, tuple[float, float]]:
    """Default box of a Monte-Carlo basin on ``owner`` (:data:`DEFAULT_BOX` for the cart-pole)."""
    return _ranges(owner, "box")


def default_plane(owner: Plant) -> tuple[str, str]:
    """The default plane of a basin: the first pendulum angle and its rate (``theta0, thetadot0``).

    Raises
    ------
    InputError
        For a plant without a pendulum angle (give the plane).
    """
    roles = owner.roles
    if not roles.angles:
        raise InputError(f"the {owner.name!r} plant has no pendulum angle; give the plane to sweep")
    names = state_coords(owner)
    return names[roles.angles[0]], names[roles.rates[0]]


def upright_state(owner: Plant) -> np.ndarray:
    """The plant's upright equilibrium (the state a basin's plane is swept around)."""
    return owner.equilibrium(owner.upright).copy()


def hanging_start(owner: Plant) -> np.ndarray:
    """The default start of a swing-up: hanging at rest with the track coordinate :data:`START_OFFSET` off.

    For the cart-pole it is :data:`PAPER_START` (case 1).

    Raises
    ------
    InputError
        For a plant without a ``"down"`` equilibrium (give the start).
    """
    if "down" not in owner.equilibria:
        raise InputError(f"the {owner.name!r} plant has no 'down' equilibrium; give the start of the swing-up, x0")
    start = owner.equilibria["down"].copy()
    start[owner.roles.track] += START_OFFSET
    return start


def variable_params(owner: Plant) -> tuple[str, ...]:
    """The parameters a robustness study may vary: every one but gravity (:data:`VARIABLE_PARAMS` on the cart-pole)."""
    return tuple(p.name for p in owner.parameters if p.unit != _GRAVITY_UNIT)


def default_vary(owner: Plant) -> tuple[str, ...]:
    """The parameters a robustness study varies by default: the masses and lengths (units kg and m).

    Examples
    --------
    >>> import pendulum
    >>> default_vary(pendulum.plant("cartpole")), default_vary(pendulum.plant("furuta"))
    (('M', 'm', 'l'), ('m_p', 'l_p', 'L_r'))
    """
    return tuple(p.name for p in owner.parameters if p.unit in ("kg", "m"))


@cache
def run_units(owner: Plant) -> dict[str, str]:
    """Units of the per-run variables on ``owner`` (the track's unit for ``peak_x``, the input's for
    ``peak_force``)."""
    from pendulum.studies._runs import RUN_VARIABLES  # the cart-pole's units (_runs imports this module)

    if is_cartpole(owner):
        return dict(RUN_VARIABLES)
    unit = track_unit(owner)
    return {
        **RUN_VARIABLES,
        "peak_force": owner.input_unit,
        "peak_x": unit,
        "final_error": f"mixed ({unit}, rad, {unit}/s, rad/s), max norm",
    }


@cache
def coordinate_attrs(owner: Plant) -> dict[str, tuple[str, str]]:
    """CF-style ``(units, long_name)`` of the coordinates a study on ``owner`` sweeps.

    Examples
    --------
    >>> import pendulum
    >>> coordinate_attrs(pendulum.plant("furuta"))["phi0"]
    ('rad', 'initial phi (the track coordinate)')
    """
    if is_cartpole(owner):
        return dict(CARTPOLE_COORDINATE_ATTRS)
    n = owner.n_states // 2
    names, units = state_coords(owner), _state_units(owner)
    out = {}
    for i in range(n):
        name = owner.state_names[i]
        if i == owner.roles.track:
            what = f"initial {name} (the track coordinate)"
        elif _is_angle(owner, i):
            upright = owner.roles.upright[owner.roles.angles.index(i)]
            what = f"initial {name} ({upright:g} upright)"
        else:
            what = f"initial {name}"
        out[names[i]] = (units[i], what)
        out[names[i + n]] = (units[i + n], f"initial rate of {name}")
    out.update({p.name: (p.unit, p.meaning) for p in owner.parameters})
    out["u_max"] = (owner.input_unit, f"input limit |{owner.input_name}| <= u_max")
    out["x_max"] = (track_unit(owner), f"track limit |{owner.track}| <= x_max")
    out["sample"] = ("1", "Monte Carlo sample")
    return out
