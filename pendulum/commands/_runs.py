"""The two controllers the comparison commands run on the paper's cases: law (9) and the energy-LQR."""

from __future__ import annotations

import math

from pendulum.errors import InputError

#: Command-line names of the controllers, and how tables and figures label them.
CONTROLLERS = {"unified": "law (9)", "energy-lqr": "energy-LQR"}


def case_controller(number: int, key: str):
    """Law (9) with the paper's gains, or EnergyLQR with its defaults, with the command x_ref of case ``number``."""
    from pendulum.model import EnergyLQR
    from pendulum.paper import paper_case

    case = paper_case(number)
    if key == "unified":
        return case.controller
    if key == "energy-lqr":
        return EnergyLQR(params=case.params, x_ref=case.controller.x_ref)
    raise InputError(f"unknown controller {key!r}; expected one of {', '.join(CONTROLLERS)}")


def check_t_final(t_final: float, option: str = "--t-final") -> float:
    """``t_final`` if it is a positive finite number of seconds, at most 1000 s, else ValueError naming the option."""
    if not (math.isfinite(t_final) and 0 < t_final <= 1000):
        raise InputError(f"{option} must be a positive number of seconds, at most 1000, got {t_final!r}")
    return t_final


def run_case(number: int, key: str, *, t_final: float, n_points: int, u_max: float | None = None):
    """One run of controller ``key`` on case ``number`` over [0, t_final], by the default method at its default
    tolerances (:func:`pendulum.simulation.default_method`, as everywhere).

    ``u_max`` (N) clips the force, as ``pendulum.simulate(..., u_max=)`` does.
    """
    from pendulum.paper import paper_case
    from pendulum.simulation import simulate

    case = paper_case(number)
    return simulate(
        case.x0,
        t_final,
        params=case.params,
        controller=case_controller(number, key),
        n_points=n_points,
        u_max=u_max,
    )
