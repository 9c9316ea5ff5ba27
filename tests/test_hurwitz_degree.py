"""hurwitz above degree 4: certified verdicts to degree 200, and a degree cap with a clear error.

References: numpy's roots of polynomials whose roots are well separated and away from the imaginary
axis (so numpy's real parts are right), and exact products of known factors.  Speed is measured in
bench/stability.py (hurwitz_by_degree), not asserted here.
"""

import numpy as np
import pytest

import pendulum
from pendulum.stability._hurwitz import MAX_DEGREE


def _well_separated(rng, n, unstable):
    """Real coefficients with roots well separated in ratio (moduli ~1.2^k) at angles 2.0-2.9 rad: Re s < 0.

    Roots spread geometrically are well conditioned in the coefficients even at degree 200 (roots
    crowded on a circle or a segment are not: their rounded coefficients have other roots).  With
    ``unstable``, one pair moves to the angle 1 rad: Re s > 0.
    """
    k = np.arange(n // 2) - n // 4
    moduli = 1.2**k * rng.uniform(0.97, 1.03, k.size)
    angles = rng.uniform(2.0, 2.9, k.size)
    if unstable:
        angles[k.size // 2] = 1.0
    z = moduli * np.exp(1j * angles)
    roots = np.concatenate([z, z.conj()] + ([np.array([-0.7])] if n % 2 else []))
    return np.real(np.poly(roots))


@pytest.mark.parametrize("n", [7, 30, 60, 120, 200])
@pytest.mark.parametrize("unstable", [False, True])
def test_hurwitz_agrees_with_numpy_roots_on_well_separated_roots(rng, n, unstable):
    coeffs = _well_separated(rng, n, unstable)
    roots = np.roots(coeffs)
    assert np.min(np.abs(roots.real) / np.abs(roots)) > 0.3  # numpy's verdict is not in doubt
    result = pendulum.hurwitz(coeffs)
    assert bool(result.stable) == bool(np.all(roots.real < 0)) == (not unstable)
    assert int(result.right) == int(np.sum(roots.real > 0))
    assert int(result.imaginary) == 0
    assert np.all(result.determinants > 0) == bool(result.stable)


@pytest.mark.parametrize("n", [10, 40, 100])
def test_products_of_known_factors(n):
    stable = np.poly(-np.arange(1, n + 1) / n)  # prod (s + k/n), k = 1..n: exact roots, all negative
    assert pendulum.hurwitz(stable).stable
    unstable = np.polymul([1.0, -1.0, 1.0], np.poly(-np.arange(1, n - 1) / n))  # (s^2 - s + 1): 1/2 +- j sqrt(3)/2
    result = pendulum.hurwitz(unstable)
    assert result.unstable and int(result.right) == 2


def test_a_batch_above_degree_4_is_decided_row_by_row(rng):
    rows = np.stack([_well_separated(rng, 40, unstable) for unstable in (False, True, False)])
    result = pendulum.hurwitz(rows)
    np.testing.assert_array_equal(result.stable, [True, False, True])
    np.testing.assert_array_equal(result.right, [0, 2, 0])


def test_a_degree_above_the_cap_is_a_clear_error():
    with pytest.raises(ValueError, match=rf"degree {MAX_DEGREE + 1} is above MAX_DEGREE = {MAX_DEGREE}"):
        pendulum.hurwitz(np.ones(MAX_DEGREE + 2))
