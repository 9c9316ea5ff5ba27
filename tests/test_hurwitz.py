"""Routh-Hurwitz verdicts against eigenvalues and chosen roots, and the exact boundary cases.

The references are the roots themselves: chosen before the polynomial is built
(numpy.poly of small Gaussian integers gives exact integer coefficients),
eigenvalues of the generated Jacobian, numpy's companion-matrix roots away from
ties, or mpmath's roots at high precision near them.
"""

import mpmath
import numpy as np
import pytest

import pendulum
from pendulum import Params
from pendulum.model import evaluate


def test_verdict_agrees_with_eigenvalues_on_100000_random_gain_sets_away_from_the_boundary(rng):
    n = 100_000
    gains = np.column_stack(
        [
            rng.uniform(-2, 20, n),
            rng.uniform(0, 400, n),
            rng.uniform(-2, 30, n),
            rng.uniform(-10, 200, n),
            np.zeros(n),
            np.zeros(n),
        ]
    )
    params = Params()
    (A,) = evaluate("A_unified_up", gains, params.vector())  # generated Jacobian, CasADi
    max_real = np.linalg.eigvals(A).real.max(axis=1)
    away = np.abs(max_real) > 1e-6
    result = pendulum.hurwitz(pendulum.charpoly("up", params=params, gains=gains))
    assert away.sum() > 99_500
    assert 10_000 < (max_real < 0).sum() < 90_000
    np.testing.assert_array_equal(result.stable[away], max_real[away] < 0)
    np.testing.assert_array_equal(result.unstable[away], max_real[away] > 0)


def test_determinants_equal_the_emitted_symbolic_hurwitz_conditions(rng):
    # derive/ computes Delta2, Delta3 as minors of the symbolic Hurwitz matrix; here they are parsed
    # with SymPy and evaluated, against the runtime's closed form on the generated coefficients.
    import sympy

    from pendulum.generated.conditions import CONDITIONS, SYMBOLS

    symbols = {name: sympy.Symbol(name) for name in SYMBOLS["unified"]}
    gains = np.column_stack(
        [
            rng.uniform(-5, 20, 200),
            rng.uniform(0, 400, 200),
            rng.uniform(-5, 30, 200),
            rng.uniform(-10, 200, 200),
            np.zeros(200),
            np.zeros(200),
        ]
    )
    plant = dict(zip(pendulum.PARAM_NAMES, Params().vector(), strict=True))
    for which in ("up", "down"):
        texts = CONDITIONS["unified"]["general"][which]["hurwitz"]
        ours = pendulum.hurwitz(pendulum.charpoly(which, params=Params(), gains=gains)).determinants
        for index, name in ((1, "Delta2"), (2, "Delta3")):
            expr = sympy.sympify(texts[name], locals=symbols).subs({symbols[k]: v for k, v in plant.items()})
            f = sympy.lambdify([symbols[k] for k in ("k1", "k2", "k3", "k4")], expr, "numpy")
            emitted = f(*gains[:, :4].T)
            scale = np.abs(emitted).max()  # they span many orders of magnitude
            np.testing.assert_allclose(ours[:, index] / scale, emitted / scale, rtol=0, atol=1e-10)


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
    assert not result.stable and not result.unstable and result.boundary
    assert result.first_failure == 3
    assert result.right == 0 and result.imaginary == 2


def test_one_right_half_plane_root_is_unstable_and_names_the_failing_determinant():
    result = pendulum.hurwitz(np.poly([0.5, -1, -2, -3]))
    assert result.unstable and not result.stable
    assert result.first_failure == 4  # only a4 < 0: Delta4 = a4 Delta3 decides


def test_leading_coefficient_is_normalised_away():
    a = pendulum.hurwitz([2, 6, 6, 6, 4])  # 2 * (s^4 + 3 s^3 + 3 s^2 + 3 s + 2)
    b = pendulum.hurwitz([-1, -3, -3, -3, -2])
    np.testing.assert_array_equal(a.determinants, [3, 6, 0, 0])
    np.testing.assert_array_equal(b.determinants, [3, 6, 0, 0])


@pytest.mark.parametrize(
    "bad, match",
    [
        ([1, np.nan, 2], "NaN"),
        ([0, 1, 2], "leading coefficient"),
        ([1], "degree"),
        (np.ones((2, 2, 2)), "shape"),
        ("abc", "real numbers"),
    ],
)
def test_bad_coefficients_raise_value_error(bad, match):
    with pytest.raises(ValueError, match=match):
        pendulum.hurwitz(bad)


def _counts_from_roots(roots):
    roots = np.asarray(roots, dtype=complex)
    return int((roots.real > 0).sum()), int((roots.real == 0).sum())


def _assert_verdict(result, right, imaginary):
    assert (int(result.right), int(result.imaginary)) == (right, imaginary)
    assert bool(result.stable) == (right == 0 and imaginary == 0)
    assert bool(result.unstable) == (right > 0)
    assert bool(result.boundary) == (right == 0 and imaginary > 0)


CHOSEN_ROOTS = {
    "s + 2": [-2],
    "s": [0],
    "s - 2": [2],
    "s^2 + 1": [1j, -1j],
    "s^2 - 1": [1, -1],
    "s (s + 1)": [0, -1],
    "s^2 - 2 s + 2": [1 + 1j, 1 - 1j],
    "s^3": [0, 0, 0],
    "s (s^2 + 1)": [0, 1j, -1j],
    "(s - 1)(s^2 + 1)": [1, 1j, -1j],
    "(s + 1)^3": [-1, -1, -1],
    "(s^2 + 1)(s + 1)(s + 2)": [1j, -1j, -1, -2],
    "(s^2 + 1)^2": [1j, -1j, 1j, -1j],
    "s (s + 1)(s + 2)(s + 3)": [0, -1, -2, -3],
    "s^2 (s + 1)^2": [0, 0, -1, -1],
    "(s - 1)(s + 1)(s + 2)(s + 3)": [1, -1, -2, -3],
    "(s^2 + 4)(s^2 - 2 s + 2)": [2j, -2j, 1 + 1j, 1 - 1j],
    "(s^2 + 1)(s^2 + 4), odd coefficients zero": [1j, -1j, 2j, -2j],
    "s^4 - 1": [1, -1, 1j, -1j],
    "s^4 + 4, a quadruple symmetric about 0": [1 + 1j, 1 - 1j, -1 + 1j, -1 - 1j],
    "(s - 1)^2 (s + 2)^2": [1, 1, -2, -2],
    "s^4": [0, 0, 0, 0],
    "s (s^2 + 1)(s^2 + 2 s + 5)": [0, 1j, -1j, -1 + 2j, -1 - 2j],
    "(s^2 - 4)(s^2 + 1)(s + 3)": [2, -2, 1j, -1j, -3],
    "(s + 1)(s^2 + 1)^2": [-1, 1j, -1j, 1j, -1j],
    "(s^2 + 1)(s^2 - 2 s + 5)(s + 1)(s + 3)": [1j, -1j, 1 + 2j, 1 - 2j, -1, -3],
    "(s^2 + 1)^3": [1j, -1j] * 3,
    "(s^4 + 4)(s^2 + 4)": [1 + 1j, 1 - 1j, -1 + 1j, -1 - 1j, 2j, -2j],
    "s^2 (s - 1)^2 (s^2 + 9)": [0, 0, 1, 1, 3j, -3j],
}


@pytest.mark.parametrize("roots", CHOSEN_ROOTS.values(), ids=CHOSEN_ROOTS.keys())
def test_root_counts_equal_those_of_the_chosen_roots(roots):
    coeffs = np.real_if_close(np.poly(roots))
    assert np.isrealobj(coeffs) and np.all(coeffs == np.round(coeffs))  # exactly the intended polynomial
    result = pendulum.hurwitz(coeffs)
    _assert_verdict(result, *_counts_from_roots(roots))
    assert result.first_failure == (0 if result.stable else np.argmax(result.determinants <= 0) + 1)


# Coefficients given directly; their roots (numpy) are simple and either on the axis or far from it.
GIVEN_COEFFICIENTS = {
    "s^4 + 1 (the issue)": [1, 0, 0, 0, 1],
    "s^4 + s^2 + 1": [1, 0, 1, 0, 1],
    "s^6 + 1 = (s^2 + 1)(s^4 - s^2 + 1)": [1, 0, 0, 0, 0, 0, 1],
    "s^4 + s^3 + 2 s^2 + 2 s + 3, a zero leading Routh element": [1, 1, 2, 2, 3],
    "s^5 + 2 s^4 + 2 s^3 + 4 s^2 + 11 s + 10, a zero leading Routh element": [1, 2, 2, 4, 11, 10],
    "(s + 1)(s^2 + 1)(s^2 + 2)": [1, 1, 3, 3, 2, 2],
    "s^3 + 2": [1, 0, 0, 2],
    "s^5 + 1": [1, 0, 0, 0, 0, 1],
    "pendulum charpoly at k1=2, k2=21, k3=1e-4, k4=0 (the issue)": [1.0, 0.0, 1.1600000000000026, -0.0, 39.24],
}


@pytest.mark.parametrize("coeffs", GIVEN_COEFFICIENTS.values(), ids=GIVEN_COEFFICIENTS.keys())
def test_root_counts_equal_those_of_numpy_roots_for_given_coefficients(coeffs):
    real = np.roots(coeffs).real
    on_axis = np.abs(real) < 1e-9
    assert np.all(on_axis | (np.abs(real) > 1e-3))  # the reference is unambiguous
    _assert_verdict(pendulum.hurwitz(coeffs), int((real > 1e-3).sum()), int(on_axis.sum()))


def test_issue_gains_with_vanishing_determinants_are_unstable_like_the_eigenvalues():
    gains = pendulum.Unified(k1=2.0, k2=21.0, k3=1e-4, k4=0.0)  # k3 = beta: a1 = 0 and a3 = 0 exactly
    coeffs = pendulum.charpoly("up", params=Params(), controller=gains)
    eig = pendulum.eigenvalues("up", params=Params(), controller=gains)
    assert np.all(np.abs(eig.real) > 1.0)  # +-1.686 +- 1.850j
    result = pendulum.hurwitz(coeffs)
    assert result.unstable and not result.boundary
    assert result.right == (eig.real > 0).sum() == 2 and result.imaginary == 0


def _random_integer_roots(rng, degree):
    roots = []
    while len(roots) < degree:
        if degree - len(roots) >= 2 and rng.random() < 0.5:
            re, im = rng.integers(-2, 3), rng.integers(1, 4)  # re == 0: a pair on the axis
            roots += [complex(re, im), complex(re, -im)]
        else:
            roots.append(complex(rng.integers(-2, 3)))  # 0 included
    return np.array(roots)


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5, 6])
def test_random_polynomials_with_integer_roots_have_the_counts_of_those_roots(rng, degree):
    chosen = [_random_integer_roots(rng, degree) for _ in range(250)]
    coeffs = np.array([np.poly(r).real for r in chosen])
    assert np.all(coeffs == np.round(coeffs))
    expected = np.array([_counts_from_roots(r) for r in chosen])
    assert (expected[:, 1] > 0).sum() > 25 and (expected[:, 1] == 0).sum() > 25  # axis roots, and none
    result = pendulum.hurwitz(coeffs)
    np.testing.assert_array_equal(result.right, expected[:, 0])
    np.testing.assert_array_equal(result.imaginary, expected[:, 1])
    np.testing.assert_array_equal(result.stable, (expected == 0).all(axis=1))
    np.testing.assert_array_equal(result.unstable, expected[:, 0] > 0)
    np.testing.assert_array_equal(result.boundary, (expected[:, 0] == 0) & (expected[:, 1] > 0))
    # the determinants' signs agree with the verdict, and first_failure names the first nonpositive one
    np.testing.assert_array_equal(result.stable, (result.determinants > 0).all(axis=1))
    failing = result.determinants <= 0
    np.testing.assert_array_equal(result.first_failure, np.where(result.stable, 0, np.argmax(failing, axis=1) + 1))


def test_100000_random_generic_quartics_agree_with_the_sign_of_the_largest_real_part(rng):
    n = 100_000
    coeffs = np.hstack([np.ones((n, 1)), rng.uniform(-1, 6, (n, 4))])
    companion = np.zeros((n, 4, 4))  # numpy.roots' own method, batched
    companion[:, 0, :] = -coeffs[:, 1:]
    companion[:, [1, 2, 3], [0, 1, 2]] = 1.0
    real = np.linalg.eigvals(companion).real
    away = np.abs(real).min(axis=1) > 1e-7
    assert away.sum() > 99_900 and 10_000 < (real.max(axis=1) < 0).sum() < 90_000
    result = pendulum.hurwitz(coeffs)
    np.testing.assert_array_equal(result.stable[away], real.max(axis=1)[away] < 0)
    np.testing.assert_array_equal(result.unstable[away], real.max(axis=1)[away] > 0)
    np.testing.assert_array_equal(result.right[away], (real > 0).sum(axis=1)[away])
    np.testing.assert_array_equal(result.imaginary[away], 0)


def test_generic_quartics_are_all_decided_by_the_floating_point_pass(rng, monkeypatch):
    from pendulum.stability import _hurwitz

    calls = []
    exact = _hurwitz._exact_counts
    monkeypatch.setattr(_hurwitz, "_exact_counts", lambda p: calls.append(p) or exact(p))
    pendulum.hurwitz(np.hstack([np.ones((20_000, 1)), rng.uniform(-1, 6, (20_000, 4))]))
    assert calls == []
    pendulum.hurwitz([[1, 3, 3, 3, 2], [1, 3, 3, 3, 2.5]])  # the boundary row, and only it, is exact
    assert len(calls) == 1


def test_batch_and_single_rows_give_the_same_result(rng):
    generic = np.hstack([rng.uniform(0.5, 2, (40, 1)), rng.uniform(-1, 4, (40, 4))])
    special = np.array([np.poly(_random_integer_roots(rng, 4)).real for _ in range(40)])
    coeffs = np.vstack([generic, special])
    batch = pendulum.hurwitz(coeffs)
    assert batch.boundary.any() and batch.stable.any() and batch.unstable.any()
    for i, row in enumerate(coeffs):
        single = pendulum.hurwitz(row)
        assert np.shape(single.stable) == () and single.determinants.shape == (4,)
        for name in ("stable", "unstable", "boundary", "first_failure", "right", "imaginary"):
            assert getattr(single, name) == getattr(batch, name)[i], (name, row)
        np.testing.assert_array_equal(single.determinants, batch.determinants[i])


@pytest.mark.parametrize(
    "coeffs",
    [
        [1, 3, 3, 3, 2 + 2.0**-40],  # the +-j pair of (s^2 + 1)(s + 1)(s + 2) pushed right: Delta3 = -9 * 2^-40
        [1, 3, 3, 3, 2 - 2.0**-40],  # ... and left
        [1, 3, 3 + 2.0**-51, 3, 2],  # ... left by the last bit of a2
        [1, 2.0**-60, 0, 0, 1],  # s^4 + 1 with a tiny a1
        [1, 2.0**-30, 2, 0, 1],  # (s^2 + 1)^2 with a tiny a1: the double pair splits across the axis
        [1, 2.0**-30, 2, 2.0**-29, 1],  # ... and with Delta2 = 0 exactly
        [1, 1e-8, 1, 1e-8 * (1 - 2.0**-52), 0.25],
    ],
    ids=["right", "left", "a2", "tiny a1", "split pair", "delta2 zero", "near cancelling"],
)
def test_near_ties_are_decided_like_high_precision_roots(coeffs):
    with mpmath.workdps(80):
        roots = mpmath.polyroots([mpmath.mpf(c) for c in coeffs], maxsteps=500, extraprec=400)
        real = [mpmath.re(r) for r in roots]
    assert min(abs(x) for x in real) > 1e-40  # far beyond the 80 digits' error
    _assert_verdict(pendulum.hurwitz(coeffs), sum(x > 0 for x in real), 0)


@pytest.mark.parametrize("scale", [2.0**-200, 2.0**-100, 1.0, 2.0**100, 2.0**200])
def test_scaling_the_roots_by_a_power_of_two_keeps_the_counts(scale):
    # p(s / scale) scale^n: roots times scale, coefficients a_k scale^k exactly; outside the fast range
    for roots in ([1j, -1j, -1, -2], [1 + 1j, 1 - 1j, -1, -3], [0, -1, -2, -3], [-1, -2, -3, -4]):
        coeffs = np.poly(roots).real * scale ** np.arange(5)
        _assert_verdict(pendulum.hurwitz(coeffs), *_counts_from_roots(roots))
