"""The two controllers the comparison commands run on the paper's cases: law (9) and the energy-LQR."""

from __future__ import annotations

import math
from functools import lru_cache

from pendulum.errors import InputError

#: Command-line names of the controllers, and how tables and figures label them.
CONTROLLERS = {"unified": "law (9)", "energy-lqr": "energy-LQR"}


def case_controller(number: int, key: str, params=None):
    """Law (9) with the paper's gains, or EnergyLQR with its defaults, with the command x_ref of case ``number``.

    The energy-LQR is designed for ``params`` (default: the case's plant), the plant it swings up."""
    from pendulum.model import EnergyLQR
    from pendulum.paper import paper_case

    case = paper_case(number)
    if key == "unified":
        return case.controller
    if key == "energy-lqr":
        return EnergyLQR(params=case.params if params is None else params, x_ref=case.controller.x_ref)
    raise InputError(f"unknown controller {key!r}; expected one of {', '.join(CONTROLLERS)}")


def check_t_final(t_final: float, option: str = "--t-final") -> float:
    """``t_final`` if it is a positive finite number of seconds, at most 1000 s, else ValueError naming the option."""
    if not (math.isfinite(t_final) and 0 < t_final <= 1000):
        raise InputError(f"{option} must be a positive number of seconds, at most 1000, got {t_final!r}")
    return t_final


def run_case(number: int, key: str, *, t_final: float, n_points: int, u_max: float | None = None, params=None):
    """One run of controller ``key`` on case ``number`` over [0, t_final], by the default method at its default
    tolerances (:func:`pendulum.simulation.default_method`, as everywhere).

    ``u_max`` (N) clips the force, as ``pendulum.simulate(..., u_max=)`` does; ``params`` is the plant (default:
    the case's), that the energy-LQR is designed for.
    """
    from pendulum.paper import paper_case
    from pendulum.simulation import simulate

    case = paper_case(number)
    params = case.params if params is None else params
    return simulate(
        case.x0,
        t_final,
        params=params,
        controller=case_controller(number, key, params),
        n_points=n_points,
        u_max=u_max,
    )


# -- the other plants (``pendulum animate --plant``, ``pendulum compare --plant``) -----------------------------

#: Controllers of a plant other than the cart-pole (``--controller``): lqr is every plant's, the others are
#: the swing-ups of :data:`SWING_UPS`.
PLANT_CONTROLLERS = {"lqr": "LQR", "energy-lqr": "energy-LQR", "furuta-unified": "unified law (Furuta)"}

#: The swing-up controllers of each plant, beside its LQR.
SWING_UPS = {"furuta": ("energy-lqr", "furuta-unified")}


def plant_controller(chosen, params, key: str):
    """The controller ``--controller key`` of a plant other than the cart-pole, designed for ``params``.

    Parameters
    ----------
    chosen : Plant
        The plant (``pendulum.plant(name)``).
    params : Params
        Its parameters: the model the controller is designed on.
    key : str
        A key of :data:`PLANT_CONTROLLERS` that the plant has (``"lqr"``, or one of its :data:`SWING_UPS`).

    Returns
    -------
    Controller

    Raises
    ------
    InputError
        If the plant has no controller ``key``; the message names ``--controller`` and the valid choices.
    """
    from pendulum.model import LQR, EnergyLQR, FurutaUnified

    available = ("lqr", *SWING_UPS.get(chosen.name, ()))
    if key not in available:
        remedy = " (furuta-unified, its analogue, swings up --plant furuta)" if key == "unified" else ""
        what = "is the cart-pole's law (9)" if key == "unified" else f"is not a controller of the {chosen.name} plant"
        raise InputError(
            f"--controller {key} {what}; for --plant {chosen.name} choose {' or '.join(available)}{remedy}"
        )
    if key == "lqr":
        return LQR(params=params)
    if key == "energy-lqr":  # the QUBE-Servo 2's energy scale is ~1e-2 J: k_E ~1e4 times the cart-pole's
        return EnergyLQR(params=params, k_E=3e4, R=50.0)
    return FurutaUnified()


def plant_keys(chosen) -> tuple[str, ...]:
    """The controllers ``pendulum compare --plant`` runs on a plant: its swing-ups where it has any (from
    hanging an LQR has nothing to show), else its LQR (from a tilt)."""
    return SWING_UPS.get(chosen.name, ("lqr",))


def default_start(chosen, key: str) -> list[float]:
    """The start of ``--plant`` when no ``--x0`` is given: every pendulum angle 0.1 rad from upright for the LQR,
    0.01 rad from hanging (towards upright) for a swing-up; at rest, the track coordinate at 0."""
    angles = list(chosen.roles.angles)
    if key == "lqr":
        start = chosen.equilibrium(chosen.upright).copy()
        start[angles] += 0.1
    else:
        start = chosen.equilibrium("down").copy()
        start[angles] -= 0.01
    return start.tolist()


def track_unit(chosen) -> str:
    """The unit of the plant's track coordinate: rad for an arm's angle (Furuta), m for a cart."""
    return "rad" if chosen.track in chosen.angles else "m"


# -- the cart-pole under limits (``pendulum compare --u-max U --x-max X``) -------------------------------------

#: The controllers compared under limits, by ``controller.name``, and how tables label them.
LIMIT_CONTROLLERS = {
    "unified": "law (9)",
    "energy_lqr": "energy-LQR",
    "trajectory_lqr": "trajectory LQR",
    "mpc": "NMPC",
}

#: Sample times, s, of the sampled controllers (zero-order hold).  NMPC at 50 Hz: a solve takes a few ms (its
#: first, with its swing-up guess, ~2 s).  Trajectory LQR costs microseconds a sample and runs at 500 Hz: at
#: 50 Hz the 20 % longer pendulum left the 0.5 m track at 1.2 s; at 200 Hz it balanced with 4 mm to spare
#: (both measured from case 1's start, 20 N).
SAMPLE_TIMES = {"trajectory_lqr": 0.002, "mpc": 0.02}

#: The trajectory LQR's plan is the least-time swing-up at these fractions of u_max and x_max, so that the
#: feedback keeps 10 % of the force and 20 % of the track for its corrections (tests/test_trajectory_lqr.py).
PLAN_MARGIN = {"u_max": 0.9, "x_max": 0.8}

#: Intervals of the plan (the ~18 ms of tests/test_trajectory_lqr.py for a ~1.1 s swing-up).
PLAN_INTERVALS = 60

#: The trajectory LQR's weights: the identity weighs the cart too little for a short track (a heavier
#: pendulum with Q = I, R = 1 leaves a 0.5 m track in the catch, tests/test_trajectory_lqr.py).
TRACKER_Q = (100.0, 100.0, 1.0, 1.0)
TRACKER_R = 0.1


def model_errors(given: dict[str, float], fraction: float) -> dict[str, object]:
    """The plants a comparison under limits is simulated on: the nominal (the paper's cart-pole with ``given``
    changed) and, unless ``fraction`` is 0, the same with ``m`` and with ``l`` times ``1 + fraction``.

    ``J`` is left to follow ``m`` and ``l`` (``J = m l^2 / 3``, the paper's rod) unless ``given`` sets it.

    Returns
    -------
    dict of str to Params
        ``{"nominal": ..., "m x 1.2": ..., "l x 1.2": ...}`` for ``fraction = 0.2``.
    """
    from pendulum.model import Params

    nominal = Params(**given)
    plants = {"nominal": nominal}
    if fraction:
        factor = 1.0 + fraction
        for name in ("m", "l"):
            plants[f"{name} x {factor:g}"] = Params(**{**given, name: getattr(nominal, name) * factor})
    return plants


def limit_controller(name: str, *, params, u_max: float, x_max: float, x0):
    """Controller ``name`` of :data:`LIMIT_CONTROLLERS`, designed on ``params`` for ``|u| <= u_max``, ``|x| <= x_max``.

    Law (9) has the paper's gains and the energy-LQR its defaults (neither knows the limits); the trajectory LQR
    tracks the least-time swing-up from ``x0`` planned within :data:`PLAN_MARGIN` of the limits, with
    :data:`TRACKER_Q` and :data:`TRACKER_R`; the NMPC (:class:`pendulum.MPC`, its defaults) predicts
    with ``params`` under the limits themselves, sampled every ``SAMPLE_TIMES["mpc"]``.

    Raises
    ------
    InputError
        If the trajectory LQR's plan is not found (IPOPT's message).
    """
    from pendulum.model import EnergyLQR, Unified

    if name == "unified":
        return Unified()
    if name == "energy_lqr":
        return EnergyLQR(params=params)
    if name == "trajectory_lqr":
        from pendulum.optimal import TrajectoryLQR

        plan = _plan(params, u_max * PLAN_MARGIN["u_max"], x_max * PLAN_MARGIN["x_max"], tuple(map(float, x0)))
        return TrajectoryLQR(plan, Q=TRACKER_Q, R=TRACKER_R)
    if name == "mpc":
        from pendulum.optimal import MPC

        # a new one for every run: it keeps its previous plan and a log of its solves
        return MPC(params=params, u_max=u_max, x_max=x_max, sample_time=SAMPLE_TIMES["mpc"])
    raise InputError(f"unknown controller {name!r}; expected one of {', '.join(LIMIT_CONTROLLERS)}")


@lru_cache(maxsize=8)  # a plan is a pure function of its inputs, and its solve is the slow part (~2 s)
def _plan(params, u_max: float, x_max: float, start: tuple[float, ...]):
    from pendulum.optimal import swing_up

    return swing_up(params=params, u_max=u_max, x_max=x_max, start=list(start), intervals=PLAN_INTERVALS)
