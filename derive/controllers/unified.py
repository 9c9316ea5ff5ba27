"""The unified swing-up and stabilising controller, law (9), and the linear law (7) it extends."""

import sympy as sp

from derive.controllers import ControlLaw
from derive.symbols import M, g, l, m, theta, thetadot, x, xdot

# Controller gains of law (9) and the cart position command of Section IV.
k1, k2, k3, k4, c, x_ref = sp.symbols("k1 k2 k3 k4 c x_ref", real=True)
GAINS = (k1, k2, k3, k4, c, x_ref)

#: The gains that enter the linearisation at rest (c multiplies a cubic term; x_ref only shifts x).
LINEAR_GAINS = (k1, k2, k3, k4)


def law_linear() -> sp.Expr:
    """Eq. (7): u = k1 x + k2 theta + k3 xdot + k4 thetadot."""
    return k1 * x + k2 * theta + k3 * xdot + k4 * thetadot


def law_unified() -> sp.Expr:
    """Eq. (9) with the position command of Section IV.

    u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot
    """
    return k1 * (x - x_ref) + k2 * sp.sin(theta) + (k3 - c * thetadot**2) * xdot + k4 * thetadot


def equilibrium(p: sp.Expr, law: str) -> dict[sp.Symbol, sp.Expr]:
    """The paper's equilibrium family: eq. (8) for law (7), eq. (10) for law (9) (with x_ref)."""
    if law == "linear":
        return {x: -k2 * p * sp.pi / k1, theta: p * sp.pi, xdot: 0, thetadot: 0}
    if law == "unified":
        return {x: x_ref, theta: p * sp.pi, xdot: 0, thetadot: 0}
    raise ValueError(f"unknown law {law!r}; expected 'linear' or 'unified'")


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


UNIFIED = ControlLaw(
    name="unified",
    summary="The unified control law (9) with the position command x_ref of Section IV",
    gains=GAINS,
    gain_doc={
        "k1": "cart position gain, N/m",
        "k2": "gain on sin(theta), N",
        "k3": "cart velocity gain, N s/m",
        "k4": "angular velocity gain, N s/rad",
        "c": "coupled-dissipation coefficient, N s^3/(m rad^2)",
        "x_ref": "commanded cart position, m",
    },
    law=law_unified(),
    equilibria={"up": equilibrium(0, "unified"), "down": equilibrium(1, "unified")},
    paper_assumptions={c: 0},
    bound_gain=k2,
    partial_gain=k4,
)
