"""The Furuta analogue of the unified law (9), with the signs that make the pendulum's pivot chase its centre of mass.

    tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot

on the rotary pendulum of derive/plants/furuta.py (state ``[phi, theta, phidot, thetadot]``, ``theta = 0``
upright, input the arm torque ``tau``).

**The signs, from the dynamics.**  The mass matrix of the plant is (derive/plants/_derive.py)

    D = [[J_r + m_p L_r^2 + (J_p + m_p l_p^2) sin(theta)^2, -m_p L_r l_p cos(theta)],
         [-m_p L_r l_p cos(theta),                           J_p + m_p l_p^2        ]]

and at rest upright (``theta = 0``), with ``a = J_r + m_p L_r^2``, ``b = m_p L_r l_p``, ``d = J_p + m_p l_p^2``,
the linearised equations are ``a phiddot - b thetaddot = tau - b_r phidot`` and
``-b phiddot + d thetaddot = m_p g l_p theta - b_p thetadot``, so

    thetaddot = (b tau + a m_p g l_p theta - b b_r phidot - a b_p thetadot) / (a d - b^2):

a positive torque raises ``theta``.  On the cart-pole the coupling ``D[0][1] = +m l cos(theta)`` has the other
sign, and a positive force lowers it (``thetaddot = (-m l F + ...) / det D``).  Geometrically: at ``phi = 0``
the pivot is at ``(L_r, 0)`` and moves along ``+y`` as ``phi`` grows, while the centre of mass is at
``(L_r, -l_p sin(theta))``; ``theta > 0`` puts it behind the pivot.  The pivot chases the centre of mass when
``tau`` has the sign of ``-sin(theta)``, and so the terms in ``theta`` carry a minus sign.  This is law (9)
under the correspondence ``x <-> L_r phi`` (the pivot's arc length), ``theta <-> -theta`` (the cart-pole's
centre of mass sits ahead of its pivot, at ``x + l sin(theta)``, for ``theta > 0``) and ``F <-> tau / L_r``, with
the gains rescaled.  With these signs the closed-loop conditions take the paper's form with all gains positive
(``python -m derive`` emits them into generated/conditions.py; ``pendulum conditions --plant furuta``):

- upright, ``a4 = g k1 l_p m_p / Delta`` with ``Delta = det D(0) = J_p J_r + J_p L_r^2 m_p + J_r l_p^2 m_p``,
  so ``k1 > 0``; ``a3 > 0`` iff ``k3 > b_r + b_p k1 / (g l_p m_p)``; ``a1 > 0`` iff
  ``L_r l_p m_p k4 > (J_p + m_p l_p^2)(k3 - b_r) - b_p (J_r + m_p L_r^2)``; ``a2`` is affine in ``k2`` with the
  slope ``L_r l_p m_p / Delta > 0``, and ``Delta3 > 0`` is one lower bound on ``k2``, as on the cart-pole;
- hanging, ``a4 = -g k1 l_p m_p / Delta``: for every ``k1 > 0`` the hanging equilibrium is unstable (Descartes).

Written with the issue's literal signs (``+ k2 sin(theta)``, ``+ k4 thetadot``) the same region holds with ``k2``
and ``k4`` negated: the convention chooses which gains are positive, not which loops are stable.  ``c`` multiplies
a cubic term and drops out of both linearisations, as on the cart-pole.
"""

import sympy as sp

from derive.controllers import ControlLaw
from derive.plants import furuta
from derive.plants.furuta import phi, phidot, theta, thetadot

k1, k2, k3, k4, c, phi_ref = sp.symbols("k1 k2 k3 k4 c phi_ref", real=True)
GAINS = (k1, k2, k3, k4, c, phi_ref)


def law_furuta_unified() -> sp.Expr:
    """tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot."""
    return k1 * (phi - phi_ref) - k2 * sp.sin(theta) + (k3 - c * thetadot**2) * phidot - k4 * thetadot


def equilibrium(p: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    """theta = p pi at rest with the arm at phi_ref (the analogue of eq. (10))."""
    return {phi: phi_ref, theta: p * sp.pi, phidot: 0, thetadot: 0}


FURUTA_UNIFIED = ControlLaw(
    name="furuta_unified",
    summary="The Furuta analogue of law (9), tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot "
    "- k4 thetadot",
    gains=GAINS,
    gain_doc={
        "k1": "arm angle gain, N m/rad",
        "k2": "gain on -sin(theta), N m",
        "k3": "arm velocity gain, N m s/rad",
        "k4": "gain on -thetadot, N m s/rad",
        "c": "coupled-dissipation coefficient, N m s^3/rad^3",
        "phi_ref": "commanded arm angle, rad",
    },
    law=law_furuta_unified(),
    equilibria={"up": equilibrium(0), "down": equilibrium(1)},
    bound_gain=k2,
    partial_gain=k4,
    plant=furuta.SPEC,
)
