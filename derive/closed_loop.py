"""A control law on the plant: the closed loop, its equilibria and linearisations (eqs. (7)-(11))."""

from functools import cache

import sympy as sp

from derive import model
from derive.controllers import ControlLaw
from derive.symbols import STATE, F, thetadot, xdot

state = sp.Matrix(STATE)


def closed_loop(law: sp.Expr) -> sp.Matrix:
    """The state derivative of eq. (4) with F replaced by ``law``."""
    return model.state_space().subs(F, law)


def equilibrium_conditions(law: sp.Expr) -> list[sp.Expr]:
    """Equations whose common zeros are the closed-loop equilibria.

    At an equilibrium xdot = thetadot = 0, so the accelerations vanish; since
    D(q) is invertible (det D > 0) that holds iff the right side of eq. (3),
    f - v(q) = [u, m g l sin(theta)], is zero.
    """
    at_rest = {xdot: 0, thetadot: 0}
    mf = model.matrix_form()
    rhs = (mf["f"] - mf["v"]).subs(F, law).subs(at_rest)
    return [sp.simplify(r) for r in rhs]


@cache
def jacobian(controller: ControlLaw) -> sp.Matrix:
    """State Jacobian of the closed loop under ``controller``, at a general state."""
    return closed_loop(controller.law).jacobian(state)


@cache
def jacobian_at(controller: ControlLaw, which: str) -> sp.Matrix:
    """The closed-loop Jacobian at one of the controller's named equilibria, general parameters."""
    if which not in controller.equilibria:
        raise ValueError(f"{controller.name} has no equilibrium {which!r}; it has {', '.join(controller.equilibria)}")
    return sp.simplify(jacobian(controller).subs(controller.equilibria[which]))
