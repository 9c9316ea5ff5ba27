"""The derivation every plant gets from its specification: Euler-Lagrange in mass-matrix form, and the energy.

For the Lagrangian ``L = T - V``, the Rayleigh function ``R`` and the input's generalised force ``Q u``::

    d/dt dL/dqdot - dL/dq + dR/dqdot = Q u    <=>    D(q) qddot = forcing(q, qdot, u),

with the mass matrix ``D = d^2 T / dqdot^2`` and ``forcing = Q u - dR/dqdot + dL/dq - (d^2 L / dqdot dq) qdot``
(the part of d/dt dL/dqdot that does not hold qddot).  The runtime solves ``D qddot = forcing`` (CasADi's
``solve``), so no symbolic inverse of D is formed: for the double pendulum on a cart it would be 3 x 3 of
trigonometric rationals.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derive.plants._spec import PlantSpec


@cache
def mass_matrix(spec: PlantSpec) -> sp.Matrix:
    """D(q): the Hessian of the kinetic energy in the velocities."""
    return sp.hessian(spec.kinetic, sp.Matrix(spec.velocities)).applyfunc(_tidy)


@cache
def forcing(spec: PlantSpec) -> sp.Matrix:
    """The right-hand side of ``D(q) qddot = forcing(q, qdot, u)``."""
    lagrangian = spec.kinetic - spec.potential
    rows = []
    for i, (qi, vi) in enumerate(zip(spec.coordinates, spec.velocities, strict=True)):
        momentum = sp.diff(lagrangian, vi)
        velocity_part = sum((sp.diff(momentum, qj) * vj for qj, vj in zip(spec.coordinates, spec.velocities,
                                                                       strict=True)), sp.Integer(0))  # fmt: skip
        row = spec.input_force[i] - sp.diff(spec.dissipation, vi) + sp.diff(lagrangian, qi) - velocity_part
        rows.append(_tidy(row))
    return sp.Matrix(rows)


def energy(spec: PlantSpec) -> sp.Expr:
    """E = T + V."""
    return _tidy(spec.kinetic + spec.potential)


def _tidy(expr: sp.Expr) -> sp.Expr:
    """Expanded, with sin^2 + cos^2 = 1 applied (the positions of the bodies leave such sums)."""
    return sp.factor_terms(sp.trigsimp(sp.expand(expr)))


def residual(spec: PlantSpec, accelerations: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """``D qddot - forcing``, for checks against another derivation (zero on the plant's motions)."""
    return mass_matrix(spec) * sp.Matrix(accelerations) - forcing(spec)
