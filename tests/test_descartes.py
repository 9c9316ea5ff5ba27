"""Descartes' rule of signs on polynomials whose roots the test chooses."""

import numpy as np
import pytest

import pendulum
from pendulum import Params


def test_counts_on_polynomials_with_known_roots(rng):
    for _ in range(500):
        n_pos, n_neg, n_pairs, n_zero = rng.integers(0, 4), rng.integers(0, 4), rng.integers(0, 3), rng.integers(0, 2)
        roots = [*rng.uniform(0.1, 5, n_pos), *-rng.uniform(0.1, 5, n_neg), *[0.0] * n_zero]
        for _ in range(n_pairs):
            z = complex(rng.uniform(-3, 3), rng.uniform(0.2, 3))
            roots += [z, z.conjugate()]
        if not roots:
            continue
        result = pendulum.descartes(np.real(np.poly(roots)))
        assert result.positive >= n_pos and (result.positive - n_pos) % 2 == 0
        assert result.negative >= n_neg and (result.negative - n_neg) % 2 == 0
        assert result.zero == n_zero
        assert n_pos in result.possible_positive() and n_neg in result.possible_negative()


def test_exact_count_when_all_roots_are_real():
    # (s - 1)(s - 2)(s + 3)(s + 4)(s + 5): Descartes is exact when every root is real
    result = pendulum.descartes(np.poly([1, 2, -3, -4, -5]))
    assert (int(result.positive), int(result.negative)) == (2, 3)


def test_complex_roots_are_invisible_so_descartes_cannot_prove_stability():
    # s^2 - 2s + 5 (roots 1 +- 2j, right half-plane) times (s + 1): p(s) = s^3 - s^2 + 3 s + 5
    unstable = pendulum.descartes(np.poly([1 + 2j, 1 - 2j, -1]).real)
    assert unstable.possible_positive() == (2, 0)  # zero positive roots is allowed
    assert not pendulum.hurwitz(np.poly([1 + 2j, 1 - 2j, -1]).real).stable


def test_zero_coefficients_are_skipped():
    result = pendulum.descartes([1, 0, 0, 0, -1])  # s^4 - 1: one positive, one negative root
    assert (int(result.positive), int(result.negative)) == (1, 1)


def test_batches_are_counted_row_by_row():
    result = pendulum.descartes([[1, -3, 2], [1, 3, 2], [1, 0, -4]])
    np.testing.assert_array_equal(result.positive, [2, 0, 1])
    np.testing.assert_array_equal(result.negative, [0, 2, 1])
    with pytest.raises(ValueError, match="one polynomial"):
        result.possible_positive()


def test_paper_gains_upright_pattern_is_all_positive_yet_only_necessary():
    up = pendulum.descartes(pendulum.charpoly("up", params=Params(), controller=pendulum.Unified()))
    assert int(up.positive) == 0 and up.possible_negative() == (4, 2, 0)
    # the same all-positive sign pattern with a small k2 is not stable: Descartes cannot tell
    weak = pendulum.charpoly("up", params=Params(), controller=pendulum.Unified(k2=30))
    assert np.all(weak > 0) and int(pendulum.descartes(weak).positive) == 0
    assert pendulum.eigenvalues("up", params=Params(), controller=pendulum.Unified(k2=30)).real.max() > 0


def test_nan_coefficients_raise_value_error():
    with pytest.raises(ValueError, match="NaN"):
        pendulum.descartes([1, np.nan, 1])
