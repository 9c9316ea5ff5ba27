"""Controller laws (7) and (9), the closed loop, its equilibria and linearisations."""

from functools import cache

import sympy as sp

from derive import model
from derive.symbols import (
    PAPER_ASSUMPTIONS,
    STATE,
    F,
    M,
    c,
    g,
    k1,
    k2,
    k3,
    k4,
    l,
    m,
    theta,
    thetadot,
    x,
    x_ref,
    xdot,
)

state = sp.Matrix(STATE)


def law_linear() -> sp.Expr:
    """Eq. (7): u = k1 x + k2 theta + k3 xdot + k4 thetadot."""
    return k1 * x + k2 * theta + k3 * xdot + k4 * thetadot


def law_unified() -> sp.Expr:
    """Eq. (9) with the position command of Section IV.

    u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot
    """
    return k1 * (x - x_ref) + k2 * sp.sin(theta) + (k3 - c * thetadot**2) * xdot + k4 * thetadot


def closed_loop(law: sp.Expr) -> sp.Matrix:
    """The state derivative of eq. (4) with F replaced by ``law``."""
    return model.state_space().subs(F, law)


@cache
def unified_closed_loop() -> sp.Matrix:
    return closed_loop(law_unified())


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


def equilibrium(p: sp.Expr, law: str) -> dict[sp.Symbol, sp.Expr]:
    """The paper's equilibrium family: eq. (8) for law (7), eq. (10) for law (9) (with x_ref)."""
    if law == "linear":
        return {x: -k2 * p * sp.pi / k1, theta: p * sp.pi, xdot: 0, thetadot: 0}
    if law == "unified":
        return {x: x_ref, theta: p * sp.pi, xdot: 0, thetadot: 0}
    raise ValueError(f"unknown law {law!r}; expected 'linear' or 'unified'")


@cache
def closed_loop_jacobian() -> sp.Matrix:
    """State Jacobian of the unified closed loop, at a general state."""
    return unified_closed_loop().jacobian(state)


EQUILIBRIA = {"up": 0, "down": sp.pi}


@cache
def jacobian_at(which: str) -> sp.Matrix:
    """The closed-loop Jacobian at the up (theta = 0) or down (theta = pi) equilibrium, general parameters."""
    point = {x: x_ref, theta: EQUILIBRIA[which], xdot: 0, thetadot: 0}
    return sp.simplify(closed_loop_jacobian().subs(point))


def paper_A(i: int) -> sp.Matrix:
    """Eq. (11) as printed: A_1 (up, i = 1) and A_2 (down, i = 2), beta = c = 0, J = m l^2/3."""
    a = 1 / (M + m)
    d = 4 * M + m
    sign, sign1 = (-1) ** i, (-1) ** (i + 1)
    return sp.Matrix(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [4 * k1 / d, (sign1 * 4 * k2 - 3 * m * g) / d, 4 * k3 / d, 4 * k4 / d],
            [
                sign * 3 * k1 / (l * d),
                (sign1 * 3 * g / a - 3 * k2) / (l * d),
                sign * 3 * k3 / (l * d),
                sign * 3 * k4 / (l * d),
            ],
        ]
    )


def under_paper_assumptions(expr):
    """beta = 0, c = 0, J = m l^2/3, the assumptions of Section III-C."""
    return expr.subs(PAPER_ASSUMPTIONS)
