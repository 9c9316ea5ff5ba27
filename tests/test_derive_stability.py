"""derive/'s characteristic polynomials, Routh-Hurwitz conditions and Descartes patterns."""

import numpy as np
import pytest
import sympy as sp

from derive import closed_loop, stability
from derive.controllers.unified import UNIFIED, k1, k2, k3, k4
from derive.proofs import PAPER_ASSUMPTIONS
from derive.symbols import J, M, beta, g, l, m

PAPER = tuple(PAPER_ASSUMPTIONS.items())


def test_upright_polynomial_under_papers_assumptions_matches_A1_by_hand():
    # det(s I - A_1) with A_1 of eq. (11), expanded by hand: the block form
    # det(s^2 I - s A22 - A21) with d = l (4M + m).
    d = l * (4 * M + m)
    expected = [
        1,
        (3 * k4 - 4 * l * k3) / d,
        (3 * k2 - 4 * l * k1 - 3 * g * (M + m)) / d,
        3 * g * k3 / d,
        3 * g * k1 / d,
    ]
    coeffs = stability.charpoly(UNIFIED, "up", PAPER)
    assert [sp.simplify(a - b) for a, b in zip(coeffs, expected, strict=True)] == [0] * 5


def test_hanging_polynomial_under_papers_assumptions_has_negative_constant_term():
    coeffs = stability.charpoly(UNIFIED, "down", PAPER)
    assert sp.simplify(coeffs[4] + 3 * g * k1 / (l * (4 * M + m))) == 0


def test_general_polynomials_keep_J_and_beta():
    up = stability.charpoly(UNIFIED, "up")
    assert any(a.has(J) for a in up) and any(a.has(beta) for a in up)
    assert sp.simplify(up[3] - g * l * m * (k3 - beta) / (J * (M + m) + M * m * l**2)) == 0


@pytest.mark.parametrize("which", ["up", "down"])
def test_symbolic_polynomial_matches_numpy_poly_of_the_symbolic_jacobian(which):
    values = {M: 1.3, m: 0.7, l: 0.45, g: 9.81, beta: 0.2, J: 0.011, k1: 2.5, k2: 130.0, k3: 5.0, k4: 55.0}
    A = np.array(closed_loop.jacobian_at(UNIFIED, which).subs(values).evalf(), dtype=float)
    coeffs = [float(a.subs(values)) for a in stability.charpoly(UNIFIED, which)]
    np.testing.assert_allclose(coeffs, np.poly(A), rtol=1e-12)


def test_hurwitz_determinants_of_a_generic_quartic():
    a0, a1, a2, a3, a4 = sp.symbols("a0:5")
    d = stability.hurwitz_determinants([a0, a1, a2, a3, a4])
    assert sp.expand(d[1] - (a1 * a2 - a0 * a3)) == 0
    assert sp.expand(d[2] - (a3 * (a1 * a2 - a0 * a3) - a1**2 * a4)) == 0
    assert sp.expand(d[3] - a4 * d[2]) == 0


def test_routh_hurwitz_conditions_reduce_to_bounds_on_single_gains():
    conds = stability.routh_hurwitz_conditions(stability.charpoly(UNIFIED, "up", PAPER))
    explicit = {name: stability.explicit_inequality(expr, UNIFIED.gains) for name, expr in conds.items()}
    assert explicit["a1"] == sp.Gt(k4, 4 * l * k3 / 3)
    assert sp.simplify(explicit["a2"].rhs - (g * (M + m) + 4 * l * k1 / 3)) == 0 and explicit["a2"].lhs == k2
    assert explicit["a3"] == sp.Gt(k3, 0)
    assert explicit["a4"] == sp.Gt(k1, 0)


def test_hanging_equilibrium_descartes_pattern_proves_instability_for_positive_k1():
    pattern = stability.descartes_pattern(stability.charpoly(UNIFIED, "down", PAPER))
    sign, decider = pattern[4]
    # a4 has the sign of -k1: negative for every k1 > 0, so p(0) < 0 < p(+inf).
    assert sp.simplify(sp.sympify(sign + "1") * decider + k1) == 0


def test_sign_condition_splits_off_positive_factors():
    assert stability.sign_condition(-3 * g * k1 / (l * (4 * M + m))) == ("+", -k1)
    assert stability.sign_condition(g * l / M) == ("+", 1)
    assert stability.sign_condition(-g * l) == ("-", 1)


@pytest.mark.parametrize("which", ["up", "down"])
def test_delta3_is_a_lower_bound_on_k2_given_a1_and_a3_positive(which):
    from derive import proofs

    assert proofs.prove_k2_bound(which) == 0


def test_upright_k2_bound_reads_as_in_the_readme():
    terms = stability.delta3_bound_terms(stability.charpoly(UNIFIED, "up"), k2, k4, UNIFIED.gains)
    bound = sum(num / den for num, den in terms)
    D = J * (M + m) + M * m * l**2
    readme = (M + m) * g + k1 * k4 / (k3 - beta) + g * D * (k3 - beta) / (l * m * k4 - (J + m * l**2) * (k3 - beta))
    assert sp.simplify(bound - readme) == 0
    assert terms[0] == (g * (M + m), 1)


def test_delta2_follows_from_the_other_conditions():
    from derive import proofs

    assert proofs.prove_delta2_implied() == 0
