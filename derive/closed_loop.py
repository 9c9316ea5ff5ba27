"""A control law on the plant: the closed loop, its equilibria and linearisations (eqs. (7)-(11)).

A law on the paper's cart-pole closes eq. (4) of derive/model.py; a law on another plant (``ControlLaw.plant``,
a specification of derive/plants/) closes that plant's ``D(q) qddot = forcing(q, qdot, u)``.
"""

from functools import cache

import sympy as sp

from derive import model
from derive.controllers import ControlLaw
from derive.plants._derive import forcing, mass_matrix
from derive.plants._spec import PlantSpec
from derive.symbols import STATE, F, thetadot, xdot

state = sp.Matrix(STATE)


def closed_loop(law: sp.Expr, plant: PlantSpec | None = None) -> sp.Matrix:
    """The state derivative of eq. (4) with F replaced by ``law``; of ``plant``'s equations if one is given."""
    if plant is None:
        return model.state_space().subs(F, law)
    accelerations = mass_matrix(plant).LUsolve(forcing(plant).subs(plant.input, law))
    return sp.Matrix([*plant.velocities, *accelerations])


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
    plant = controller.plant
    return closed_loop(controller.law, plant).jacobian(state if plant is None else sp.Matrix(plant.state))


@cache
def jacobian_at(controller: ControlLaw, which: str) -> sp.Matrix:
    """The closed-loop Jacobian at one of the controller's named equilibria, general parameters."""
    if which not in controller.equilibria:
        raise ValueError(f"{controller.name} has no equilibrium {which!r}; it has {', '.join(controller.equilibria)}")
    if controller.plant is not None:
        return _spec_jacobian_at(controller.plant, controller.law, controller.equilibria[which])
    return sp.simplify(jacobian(controller).subs(controller.equilibria[which]))


def _spec_jacobian_at(plant: PlantSpec, law: sp.Expr, point: dict) -> sp.Matrix:
    """``[[0, I], [D^-1 dR/dstate]]`` at ``point``, where ``R = forcing(q, qdot, law)`` vanishes.

    The accelerations are ``D(q)^-1 R``; their derivative is ``D^-1 dR/dstate - D^-1 (dD/dstate) D^-1 R``, and
    the second term vanishes where ``R = 0``: so no symbolic inverse of ``D(q)`` is formed, only that of the
    constant ``D`` at the equilibrium.  That ``R = 0`` there (the point is a closed-loop equilibrium) is checked.
    """
    n = len(plant.coordinates)
    rhs = forcing(plant).subs(plant.input, law)
    residual = [sp.simplify(r.subs(point)) for r in rhs]
    if any(r != 0 for r in residual):
        raise ValueError(f"{point} is not an equilibrium of the closed loop: the forcing there is {residual}")
    lower = mass_matrix(plant).subs(point).LUsolve(rhs.jacobian(sp.Matrix(plant.state)).subs(point))
    A = sp.zeros(2 * n, 2 * n)
    A[:n, n:] = sp.eye(n)
    A[n:, :] = lower.applyfunc(sp.simplify)
    return A
