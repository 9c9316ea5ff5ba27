"""Routh-Hurwitz verdicts against eigenvalues, and the exact boundary cases."""

import numpy as np
import pytest

import pendulum
from pendulum import Params
from pendulum.functions import evaluate


def test_verdict_agrees_with_eigenvalues_on_100000_random_gain_sets_away_from_the_boundary(rng):
    n = 100_000
    gains = np.column_stack([rng.uniform(-2, 20, n), rng.uniform(0, 400, n), rng.uniform(-2, 30, n),
                             rng.uniform(-10, 200, n), np.zeros(n), np.zeros(n)])
    params = Params()
    (A,) = evaluate("A_up", gains, params.vector())  # generated Jacobian, CasADi
    max_real = np.linalg.eigvals(A).real.max(axis=1)
    away = np.abs(max_real) > 1e-6
    result = pendulum.hurwitz(pendulum.charpoly("up", params, gains))
    assert away.sum() > 99_500
    assert 10_000 < (max_real < 0).sum() < 90_000
    np.testing.assert_array_equal(result.stable[away], max_real[away] < 0)
    np.testing.assert_array_equal(result.unstable[away], max_real[away] > 0)


def test_determinants_equal_the_generated_hurwitz_closed_forms(rng):
    gains = np.column_stack([rng.uniform(-5, 20, 500), rng.uniform(0, 400, 500), rng.uniform(-5, 30, 500),
                             rng.uniform(-10, 200, 500), np.zeros(500), np.zeros(500)])
    for which in ("up", "down"):
        (emitted,) = evaluate(f"hurwitz_{which}", gains, Params().vector())
        ours = pendulum.hurwitz(pendulum.charpoly(which, Params(), gains)).determinants
        scale = np.abs(emitted).max(axis=0)  # per determinant: they span many orders of magnitude
        np.testing.assert_allclose(ours / scale, emitted / scale, rtol=0, atol=1e-10)


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5, 6])
def test_random_polynomials_of_any_degree_agree_with_their_roots(rng, degree):
    coeffs = np.hstack([rng.uniform(0.5, 2, (3000, 1)), rng.uniform(-0.3, 3, (3000, degree))])
    max_real = np.array([np.roots(c).real.max() for c in coeffs])
    result = pendulum.hurwitz(coeffs)
    np.testing.assert_array_equal(result.stable, max_real < 0)
    np.testing.assert_array_equal(result.unstable, max_real > 0)


def test_polynomial_built_from_left_half_plane_roots_is_stable():
    coeffs = np.poly([-1, -2 + 3j, -2 - 3j, -0.01])
    result = pendulum.hurwitz(coeffs)
    assert result.stable and not result.unstable and result.first_failure == 0
    assert np.all(result.determinants > 0)


def test_imaginary_pair_is_exactly_on_the_boundary():
    # (s^2 + 1)(s + 1)(s + 2): Delta3 = 3 * 6 - 3^2 * 2 = 0 in exact arithmetic and in floats
    result = pendulum.hurwitz([1, 3, 3, 3, 2])
    assert result.determinants[2] == 0.0
    assert not result.stable and not result.unstable
    assert result.first_failure == 3


def test_one_right_half_plane_root_is_unstable_and_names_the_failing_determinant():
    result = pendulum.hurwitz(np.poly([0.5, -1, -2, -3]))
    assert result.unstable and not result.stable
    assert result.first_failure == 4  # only a4 < 0: Delta4 = a4 Delta3 decides


def test_leading_coefficient_is_normalised_away():
    a = pendulum.hurwitz([2, 6, 6, 6, 4])  # 2 * (s^4 + 3 s^3 + 3 s^2 + 3 s + 2)
    b = pendulum.hurwitz([-1, -3, -3, -3, -2])
    np.testing.assert_array_equal(a.determinants, [3, 6, 0, 0])
    np.testing.assert_array_equal(b.determinants, [3, 6, 0, 0])


@pytest.mark.parametrize("bad, match", [
    ([1, np.nan, 2], "NaN"),
    ([0, 1, 2], "leading coefficient"),
    ([1], "degree"),
    (np.ones((2, 2, 2)), "shape"),
    ("abc", "real numbers"),
])
def test_bad_coefficients_raise_value_error(bad, match):
    with pytest.raises(ValueError, match=match):
        pendulum.hurwitz(bad)
