"""The identities the paper states, proved symbolically.

Each ``prove_*`` function returns the residual(s) that must be identically
zero (or, for the equilibrium sets, the solved set to compare with).  The
tests assert them, and ``python -m derive`` refuses to emit code if any fails.
"""

from __future__ import annotations

import sympy as sp

from derive import closed_loop, model, stability
from derive.controllers import energy_lqr, unified
from derive.controllers.unified import UNIFIED, k1, k2, x_ref
from derive.model import qddot, qdot, trig_cancel
from derive.symbols import PAPER_PLANT, F, J, M, beta, g, l, m, theta, thetadot, x, xdot

PAPER_ASSUMPTIONS = {**PAPER_PLANT, **UNIFIED.paper_assumptions}


def _is_zero(expr) -> bool:
    exprs = expr if isinstance(expr, sp.MatrixBase) else [expr]
    return all(trig_cancel(e) == 0 for e in exprs)


def prove_D_symmetric() -> sp.Matrix:
    D = model.matrix_form()["D"]
    return D - D.T


def prove_det_D() -> tuple[sp.Expr, sp.Expr]:
    """det D against both of the paper's forms: (M+m)(J+ml^2) - (ml cos)^2 = M m l^2 + (M+m) J + m^2 l^2 sin^2."""
    det = model.matrix_form()["D"].det()
    first = (M + m) * (J + m * l**2) - (m * l * sp.cos(theta)) ** 2
    second = M * m * l**2 + (M + m) * J + m**2 * l**2 * sp.sin(theta) ** 2
    return det - first, det - second


def prove_skew_symmetry() -> sp.Matrix:
    """N = Ddot - 2C is skew-symmetric: N + N^T = 0."""
    mf = model.matrix_form()
    D, C = mf["D"], mf["C"]
    Ddot = sum((D.diff(qi) * qdi for qi, qdi in zip(model.q, qdot, strict=True)), sp.zeros(2, 2))
    N = Ddot - 2 * C
    return N + N.T


def prove_potential_gradient() -> tuple[sp.Expr, sp.Expr]:
    """dP/dtheta = -m g l sin(theta), and it is the second entry of v(q)."""
    dP = model.potential_energy().diff(theta)
    return dP + m * g * l * sp.sin(theta), model.matrix_form()["v"][1] - dP


def prove_matrix_form() -> sp.Matrix:
    """Eq. (3) built from D, C, R, v, f reproduces the Euler-Lagrange residuals."""
    mf = model.matrix_form()
    eq3 = mf["D"] * qddot + mf["C"] * qdot + mf["R"] * qdot + mf["v"] - mf["f"]
    return eq3 - model.euler_lagrange()


def paper_equations_1_2() -> sp.Matrix:
    """Eqs. (1)-(2) as printed, written as residuals (left side minus right side)."""
    xdd, thdd = qddot
    return sp.Matrix(
        [
            (M + m) * xdd + m * l * sp.cos(theta) * thdd + beta * xdot - m * l * sp.sin(theta) * thetadot**2 - F,
            m * l * sp.cos(theta) * xdd + (J + m * l**2) * thdd - m * g * l * sp.sin(theta),
        ]
    )


def prove_equations_1_2() -> sp.Matrix:
    return model.euler_lagrange() - paper_equations_1_2()


def state_space_differences() -> dict[str, sp.Expr]:
    """Derived eq. (4) (J = m l^2/3) minus the printed eq. (4), per term; only non-zero entries."""
    f0, b = model.drift_and_input()
    paper_f0, paper_b = model.paper_state_space()
    out = {}
    for name, derived, printed in (("drift", f0, paper_f0), ("input", b, paper_b)):
        for i in range(4):
            diff = trig_cancel(model.with_rod_inertia(derived[i]) - printed[i])
            if diff != 0:
                out[f"{name}[x{i + 1}]"] = diff
    return out


def equilibrium_set(law: str) -> tuple[sp.Set, sp.Expr]:
    """Solve the equilibrium conditions: the set of theta, and x as a function of theta.

    For law (7) this gives theta in pi Z and x = -k2 theta / k1 (eq. (8));
    for law (9) theta in pi Z and x = x_ref (eq. (10)), because sin(p pi) = 0.
    """
    u = unified.law_linear() if law == "linear" else unified.law_unified()
    force, gravity = closed_loop.equilibrium_conditions(u)
    thetas = sp.solveset(gravity, theta, sp.S.Reals)
    # On that set sin(theta) = 0, which the unified law's k2 sin(theta) term meets.
    force_on_set = force.subs(sp.sin(theta), 0) if law == "unified" else force
    (x_star,) = sp.solve(force_on_set, x)
    return thetas, x_star


def prove_equilibria(law: str) -> sp.Matrix:
    """The closed loop vanishes on the paper's equilibrium family, for every integer p."""
    p = sp.Symbol("p", integer=True)
    u = unified.law_linear() if law == "linear" else unified.law_unified()
    return sp.simplify(closed_loop.closed_loop(u).subs(unified.equilibrium(p, law)))


def prove_paper_A(which: str) -> sp.Matrix:
    """The general Jacobian at ``which`` equilibrium, under beta = c = 0, J = m l^2/3, minus eq. (11)."""
    i = {"up": 1, "down": 2}[which]
    return sp.simplify(closed_loop.jacobian_at(UNIFIED, which).subs(PAPER_ASSUMPTIONS) - unified.paper_A(i))


def prove_k2_bound(which: str) -> sp.Expr:
    """Delta3 = a1 a3 slope (k2 - bound): so with a1, a3 > 0, Delta3 > 0 iff k2 > bound."""
    coeffs = stability.charpoly(UNIFIED, which)
    _, a1, a2, a3, _ = coeffs
    delta3 = stability.hurwitz_determinants(coeffs)[2]
    terms = stability.delta3_bound_terms(coeffs, k2, UNIFIED.partial_gain, UNIFIED.gains)
    bound = sum(num / den for num, den in terms)
    return sp.cancel(delta3 - a1 * a3 * sp.diff(a2, k2) * (k2 - bound))


def prove_delta2_implied() -> sp.Expr:
    """Delta3 = a3 Delta2 - a1^2 a4 for any quartic, so a3, a4, Delta3 > 0 give Delta2 > 0."""
    a = sp.symbols("a0:5")
    d = stability.hurwitz_determinants([1, *a[1:]])
    return sp.expand(d[2] - (a[3] * d[1] - a[1] ** 2 * a[4]))


def prove_energy_rate() -> sp.Expr:
    """dE/dt = F xdot - beta xdot^2 along the open-loop flow."""
    return model.energy_rate() - (F * xdot - beta * xdot**2)


def _pfl_accelerations(acceleration: sp.Expr) -> sp.Matrix:
    """[xddot, thetaddot] of eq. (4) under the collocated PFL force for the commanded ``acceleration``."""
    return model.accelerations().subs(F, energy_lqr.pfl_force(acceleration))


def prove_pfl_acceleration() -> sp.Expr:
    """The PFL force makes the cart acceleration the commanded one, for any command v."""
    return _pfl_accelerations(energy_lqr.v)[0] - energy_lqr.v


def prove_pendulum_energy_rate() -> tuple[sp.Expr, sp.Expr]:
    """dE_p/dt = -m l thetadot cos(theta) xddot under PFL; with the swing-up command, the rate of the module docstring.

    ``d/dt (E_p - E_up) = -m l k_E (thetadot cos)^2 (E_p - E_up) + m l thetadot cos (k_x (x - x_ref) + k_v xdot)``.
    """
    Ep = energy_lqr.pendulum_energy()

    def rate(acceleration):
        thetaddot = _pfl_accelerations(acceleration)[1]
        return Ep.diff(theta) * thetadot + Ep.diff(thetadot) * thetaddot

    v = energy_lqr.v
    general = rate(v) + m * l * thetadot * sp.cos(theta) * v
    error = Ep - energy_lqr.upright_energy()
    c = thetadot * sp.cos(theta)
    expected = -m * l * energy_lqr.k_E * c**2 * error + m * l * c * (
        energy_lqr.k_x * (x - energy_lqr.x_ref) + energy_lqr.k_v * xdot
    )
    return general, rate(energy_lqr.commanded_acceleration()) - expected


def check_all() -> dict[str, bool]:
    """Run every proof; name -> whether it holds."""
    thetas, x_lin = equilibrium_set("linear")
    _, x_uni = equilibrium_set("unified")
    n = sp.Symbol("n", integer=True)
    # solveset returns pi Z as the even multiples (up copies) and the odd ones (down copies).
    families = {piece.lamda.expr.subs(piece.lamda.variables[0], n) for piece in thetas.args}
    return {
        "D symmetric": _is_zero(prove_D_symmetric()),
        "det D as printed": all(_is_zero(r) for r in prove_det_D()),
        "Ddot - 2C skew-symmetric": _is_zero(prove_skew_symmetry()),
        "dP/dtheta = -m g l sin(theta)": all(_is_zero(r) for r in prove_potential_gradient()),
        "eq. (3) = Euler-Lagrange": _is_zero(prove_matrix_form()),
        "Euler-Lagrange = eqs. (1)-(2)": _is_zero(prove_equations_1_2()),
        "equilibria theta in pi Z": families == {2 * sp.pi * n, 2 * sp.pi * n + sp.pi},
        "eq. (8) x* = -k2 theta*/k1": sp.simplify(x_lin + k2 * theta / k1) == 0,
        "eq. (10) x* = x_ref": x_uni == x_ref,
        "closed loop (7) vanishes on eq. (8)": _is_zero(prove_equilibria("linear")),
        "closed loop (9) vanishes on eq. (10)": _is_zero(prove_equilibria("unified")),
        "A_up = A_1 of eq. (11)": _is_zero(prove_paper_A("up")),
        "A_down = A_2 of eq. (11)": _is_zero(prove_paper_A("down")),
        "dE/dt = u xdot - beta xdot^2": _is_zero(prove_energy_rate()),
        "Delta3 > 0 iff k2 > bound (up)": prove_k2_bound("up") == 0,
        "Delta3 > 0 iff k2 > bound (down)": prove_k2_bound("down") == 0,
        "Delta2 > 0 implied by a3, a4, Delta3 > 0": prove_delta2_implied() == 0,
        "PFL force gives xddot = xddot_d": _is_zero(prove_pfl_acceleration()),
        "dE_p/dt under PFL = -m l thetadot cos(theta) xddot_d": all(_is_zero(r) for r in prove_pendulum_energy_rate()),
    }
