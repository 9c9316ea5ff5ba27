"""The identities the paper states in Sections II-III, proved symbolically by derive/."""

import pytest
import sympy as sp

from derive import closed_loop, model, proofs
from derive.controllers import unified
from derive.controllers.unified import UNIFIED, c, x_ref
from derive.proofs import PAPER_ASSUMPTIONS
from derive.symbols import J, M, beta, g, l, m, theta, thetadot, x, xdot


def zero(expr) -> bool:
    exprs = expr if isinstance(expr, sp.MatrixBase) else [expr]
    return all(model.trig_cancel(e) == 0 for e in exprs)


def test_matrix_form_has_the_papers_entries():
    # Eq. (3), entry by entry as printed in Section II-A.
    mf = model.matrix_form()
    c, s = sp.cos(theta), sp.sin(theta)
    assert mf["D"] == sp.Matrix([[M + m, m * l * c], [m * l * c, J + m * l**2]])
    assert zero(mf["C"] - sp.Matrix([[0, -m * l * s * thetadot], [0, 0]]))
    assert mf["R"] == sp.Matrix([[beta, 0], [0, 0]])
    assert mf["v"] == sp.Matrix([0, -m * g * l * s])


def test_euler_lagrange_equations_equal_printed_equations_1_and_2():
    assert zero(proofs.prove_equations_1_2())


def test_matrix_form_reproduces_euler_lagrange_equations():
    assert zero(proofs.prove_matrix_form())


def test_inertia_matrix_is_symmetric():
    assert proofs.prove_D_symmetric() == sp.zeros(2, 2)


def test_det_D_equals_both_printed_forms():
    assert all(zero(r) for r in proofs.prove_det_D())


def test_det_D_positive_for_point_mass_too():
    # The paper argues det D > 0 from J > 0; the second form shows J = 0 suffices.
    det = model.matrix_form()["D"].det().subs(J, 0)
    assert sp.factor(model.trig_cancel(det)) == sp.factor(m * l**2 * (M + m * sp.sin(theta) ** 2))


def test_Ddot_minus_2C_is_skew_symmetric():
    assert zero(proofs.prove_skew_symmetry())


def test_potential_gradient_matches_v():
    assert all(zero(r) for r in proofs.prove_potential_gradient())


def test_derived_eq4_differs_from_printed_eq4_only_in_cart_friction():
    # The printed drift of x3 has a*(... - beta*x3); the derivation gives a*(... - 4/3*beta*x3).
    diffs = proofs.state_space_differences()
    assert set(diffs) == {"drift[x3]"}
    a = 1 / (M + m)
    den = sp.Rational(4, 3) - a * m * sp.cos(theta) ** 2
    expected = -sp.Rational(1, 3) * a * beta * xdot / den
    assert zero(diffs["drift[x3]"] - expected)


def test_printed_eq4_is_exact_without_friction():
    assert all(zero(d.subs(beta, 0)) for d in proofs.state_space_differences().values())


@pytest.mark.parametrize("law", ["linear", "unified"])
def test_closed_loop_vanishes_on_papers_equilibria(law):
    # Eq. (8) for law (7), eq. (10) for law (9), for every integer p.
    assert zero(proofs.prove_equilibria(law))


def test_equilibria_of_law_7_are_exactly_eq_8():
    thetas, x_star = proofs.equilibrium_set("linear")
    n = sp.Symbol("n", integer=True)
    assert {piece.lamda.expr.subs(piece.lamda.variables[0], n) for piece in thetas.args} == {
        2 * sp.pi * n,
        2 * sp.pi * n + sp.pi,
    }
    p = sp.Symbol("p", integer=True)
    assert x_star.subs(theta, p * sp.pi) == unified.equilibrium(p, "linear")[x]


def test_equilibria_of_law_9_sit_at_the_commanded_position():
    _, x_star = proofs.equilibrium_set("unified")
    assert x_star == x_ref


@pytest.mark.parametrize("which", ["up", "down"])
def test_jacobian_reduces_to_papers_A_under_its_assumptions(which):
    assert proofs.prove_paper_A(which) == sp.zeros(4, 4)


def test_general_jacobian_keeps_friction_and_inertia():
    A = closed_loop.jacobian_at(UNIFIED, "up")
    assert A.has(beta) and A.has(J)
    assert not A.subs(PAPER_ASSUMPTIONS).has(beta)


def test_coupled_dissipation_gain_c_drops_out_of_both_linearisations():
    # c multiplies thetadot^2 xdot, a cubic term: it cannot move an eigenvalue.
    assert not closed_loop.jacobian_at(UNIFIED, "up").has(c)
    assert not closed_loop.jacobian_at(UNIFIED, "down").has(c)


def test_energy_rate_is_input_power_minus_friction_loss():
    assert zero(proofs.prove_energy_rate())


def test_the_pfl_force_gives_the_commanded_cart_acceleration_and_the_pendulum_energy_rate():
    assert zero(proofs.prove_pfl_acceleration())
    assert all(zero(r) for r in proofs.prove_pendulum_energy_rate())


def test_every_identity_the_readme_lists_is_checked_and_holds():
    # The list is written here, from derive/README.md: a proof dropped from check_all fails this test.
    expected = {
        "D symmetric",
        "det D as printed",
        "Ddot - 2C skew-symmetric",
        "dP/dtheta = -m g l sin(theta)",
        "eq. (3) = Euler-Lagrange",
        "Euler-Lagrange = eqs. (1)-(2)",
        "equilibria theta in pi Z",
        "eq. (8) x* = -k2 theta*/k1",
        "eq. (10) x* = x_ref",
        "closed loop (7) vanishes on eq. (8)",
        "closed loop (9) vanishes on eq. (10)",
        "A_up = A_1 of eq. (11)",
        "A_down = A_2 of eq. (11)",
        "dE/dt = u xdot - beta xdot^2",
        "Delta3 > 0 iff k2 > bound (up)",
        "Delta3 > 0 iff k2 > bound (down)",
        "Delta2 > 0 implied by a3, a4, Delta3 > 0",
        "PFL force gives xddot = xddot_d",
        "dE_p/dt under PFL = -m l thetadot cos(theta) xddot_d",
    }
    results = proofs.check_all()
    assert set(results) == expected
    assert [name for name, holds in results.items() if holds is not True] == []
