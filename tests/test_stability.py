"""Linearisation, characteristic polynomials and admissibility, checked against eigenvalues.

The reference in every test is something the stability code did not compute:
eigenvalues (numpy) of the complex-step Jacobian of tests/reference_model.py at the
equilibrium state, or the symbolic conditions parsed with SymPy.
"""

import numpy as np
import pytest
import sympy

import pendulum
from pendulum import Params, Unified
from pendulum.generated.conditions import CONDITIONS, SYMBOLS
from tests import reference_model as ref

SYMS = {name: sympy.Symbol(name) for name in SYMBOLS["unified"]}
GAIN_ORDER = ("k1", "k2", "k3", "k4", "c", "x_ref")
PARAM_ORDER = ("M", "m", "l", "g", "beta", "J")


def random_plants(rng, n):
    """(n, 6) plants [M, m, l, g, beta, J] over wide physical ranges."""
    M = rng.uniform(0.2, 5, n)
    m = rng.uniform(0.05, 2, n)
    l = rng.uniform(0.1, 1.5, n)
    g = rng.uniform(1, 20, n)
    beta = rng.uniform(0, 2, n)
    J = rng.uniform(0, 2, n) * m * l**2
    return np.column_stack([M, m, l, g, beta, J])


def random_gains(rng, n):
    """(n, 6) gains around the paper's, on both sides of every condition."""
    return np.column_stack(
        [
            rng.uniform(-2, 20, n),
            rng.uniform(0, 400, n),
            rng.uniform(-2, 30, n),
            rng.uniform(-10, 200, n),
            rng.uniform(0, 5, n),
            rng.uniform(-3, 3, n),
        ]
    )


def reference_max_real(which, gains, plants):
    """Largest real part of the eigenvalues of the reference Jacobian at (x_ref, 0 or pi, 0, 0)."""
    states = np.zeros((gains.shape[0], 4))
    states[:, 0] = gains[:, 5]
    states[:, 1] = 0.0 if which == "up" else np.pi
    A = ref.closed_loop_jacobian(states, gains, plants)
    return np.linalg.eigvals(A).real.max(axis=1)


def lambdified(texts):
    """Functions of (gains columns, plant columns) evaluating SymPy strings with numpy."""
    order = [SYMS[n] for n in (*GAIN_ORDER[:4], *PARAM_ORDER)]
    return [sympy.lambdify(order, sympy.sympify(t, locals=SYMS), "numpy") for t in texts]


def evaluate_all(functions, gains, plants):
    args = [*gains[:, :4].T, *plants.T]
    return np.stack([np.broadcast_to(f(*args), gains.shape[0]) for f in functions], axis=1)


def test_paper_gains_make_up_stable_and_down_unstable_for_paper_plant():
    params, gains = Params(M=1, m=1, l=0.3, beta=1e-4, g=9.81), Unified(k1=2, k2=140, k3=6, k4=60, c=3)
    up = reference_max_real("up", gains.vector()[None], params.vector()[None])[0]
    down = reference_max_real("down", gains.vector()[None], params.vector()[None])[0]
    assert up < 0 < down
    assert pendulum.hurwitz(pendulum.charpoly("up", params=params, controller=gains)).stable
    assert pendulum.hurwitz(pendulum.charpoly("down", params=params, controller=gains)).unstable
    assert pendulum.is_admissible(params=params, controller=gains)


@pytest.mark.parametrize("which", ["up", "down"])
def test_symbolic_conditions_agree_with_eigenvalues_at_1000_random_plants_and_gains(rng, which):
    plants, gains = random_plants(rng, 1000), random_gains(rng, 1000)
    reference = reference_max_real(which, gains, plants)
    clear = np.abs(reference) > 1e-7
    conditions = CONDITIONS["unified"]["general"][which]
    by_hurwitz = (evaluate_all(lambdified(conditions["hurwitz"].values()), gains, plants) > 0).all(axis=1)
    relations = [sympy.sympify(t, locals=SYMS) for t in conditions["explicit"].values()]
    explicit = lambdified(
        [r.lhs - r.rhs if isinstance(r, sympy.StrictGreaterThan) else r.rhs - r.lhs for r in relations]
    )
    by_explicit = (evaluate_all(explicit, gains, plants) > 0).all(axis=1)
    assert clear.sum() >= 990
    assert 100 < (reference[clear] < 0).sum() < 900 or which == "down"  # both verdicts well represented
    np.testing.assert_array_equal(by_hurwitz[clear], reference[clear] < 0)
    np.testing.assert_array_equal(by_explicit[clear], reference[clear] < 0)


def test_paper_form_conditions_agree_with_eigenvalues_for_beta_zero_and_rod_inertia(rng):
    plants = random_plants(rng, 1000)
    plants[:, 4] = 0.0
    plants[:, 5] = plants[:, 1] * plants[:, 2] ** 2 / 3
    gains = random_gains(rng, 1000)
    reference = reference_max_real("up", gains, plants)
    clear = np.abs(reference) > 1e-7
    verdict = (
        evaluate_all(lambdified(CONDITIONS["unified"]["paper"]["up"]["hurwitz"].values()), gains, plants) > 0
    ).all(axis=1)
    np.testing.assert_array_equal(verdict[clear], reference[clear] < 0)


@pytest.mark.parametrize("which", ["up", "down"])
def test_charpoly_matches_polynomial_of_reference_eigenvalues(rng, which):
    gains = random_gains(rng, 200)
    params = Params(M=0.7, m=0.4, l=0.45, beta=0.2, J=0.01)
    coeffs = pendulum.charpoly(which, params=params, gains=gains)
    states = np.zeros((200, 4))
    states[:, 0], states[:, 1] = gains[:, 5], (0.0 if which == "up" else np.pi)
    A = ref.closed_loop_jacobian(states, gains, params.vector())
    expected = np.array([np.poly(a) for a in A])  # from numpy's eigenvalues of each matrix
    np.testing.assert_allclose(coeffs, expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())


def test_charpoly_at_a_state_equals_numpy_poly_of_the_jacobian(rng):
    states = rng.uniform(-3, 3, (50, 4))
    gains = random_gains(rng, 50)
    coeffs = pendulum.charpoly(states, params=Params(), gains=gains)
    A = pendulum.linearize(states, params=Params(), gains=gains)
    expected = np.array([np.poly(a) for a in A])
    np.testing.assert_allclose(coeffs, expected, rtol=1e-7, atol=1e-7 * np.abs(expected).max())


def test_charpoly_at_the_upright_state_equals_the_named_equilibrium():
    gains = Unified(x_ref=1.5)
    at_state = pendulum.charpoly([1.5, 0.0, 0.0, 0.0], params=Params(), controller=gains)
    np.testing.assert_allclose(at_state, pendulum.charpoly("up", params=Params(), controller=gains), rtol=1e-8)


def test_linearize_shapes_follow_the_input_batch():
    assert pendulum.linearize("up").shape == (4, 4)
    assert pendulum.linearize("down", params=Params(), gains=[Unified().vector(), Unified(k1=1).vector()]).shape == (
        2,
        4,
        4,
    )
    assert pendulum.linearize("up", params=Params(), gains=np.ones((3, 4))).shape == (3, 4, 4)
    assert pendulum.charpoly("up", params=Params(), gains=[2, 140, 6, 60]).shape == (5,)
    assert pendulum.is_admissible(params=Params(), gains=np.ones((7, 6))).shape == (7,)


def test_four_column_gains_use_unified_defaults_for_c_and_x_ref():
    four = pendulum.linearize([0.1, 3.0, 0.4, 1.0], params=Params(), gains=[2, 140, 6, 60])
    six = pendulum.linearize([0.1, 3.0, 0.4, 1.0], params=Params(), controller=Unified())
    np.testing.assert_array_equal(four, six)


def test_is_admissible_agrees_with_eigenvalues_on_100000_random_gains(rng):
    gains = random_gains(rng, 100_000)
    params = Params()
    up = pendulum.eigenvalues("up", params=params, gains=gains).real.max(axis=1)
    down = pendulum.eigenvalues("down", params=params, gains=gains).real.max(axis=1)
    clear = (np.abs(up) > 1e-7) & (np.abs(down) > 1e-7)
    admissible = pendulum.is_admissible(params=params, gains=gains)
    assert clear.sum() > 99_000
    assert 10_000 < admissible.sum() < 90_000
    np.testing.assert_array_equal(admissible[clear], ((up < 0) & (down > 0))[clear])


def test_down_equilibrium_unstable_for_any_positive_k1(rng):
    gains = random_gains(rng, 5000)
    gains[:, 0] = rng.uniform(1e-3, 50, 5000)
    gains[:, 1:4] = rng.uniform(-500, 500, (5000, 3))  # whatever k2, k3, k4
    coeffs = pendulum.charpoly("down", params=Params(), gains=gains)
    assert np.all(coeffs[:, -1] < 0)
    assert np.all(pendulum.descartes(coeffs).proves_positive_root)
    eig = pendulum.eigenvalues("down", params=Params(), gains=gains)
    real_positive = (np.abs(eig.imag) < 1e-9) & (eig.real > 0)
    assert np.all(real_positive.any(axis=1))


def test_admissible_is_exactly_upright_stable(rng):
    gains = random_gains(rng, 20_000)
    up_stable = pendulum.hurwitz(pendulum.charpoly("up", params=Params(), gains=gains)).stable
    np.testing.assert_array_equal(pendulum.is_admissible(params=Params(), gains=gains), up_stable)


@pytest.mark.parametrize("gain", ["k1", "k2", "k3", "k4"])
def test_admissible_intervals_match_an_eigenvalue_scan(gain):
    intervals = pendulum.admissible_intervals(gain)
    column = ("k1", "k2", "k3", "k4").index(gain)
    values = np.linspace(-50, 500, 5501)
    gains = np.repeat(Unified().vector()[None], values.size, axis=0)
    gains[:, column] = values
    up = pendulum.eigenvalues("up", params=Params(), gains=gains).real.max(axis=1)
    down = pendulum.eigenvalues("down", params=Params(), gains=gains).real.max(axis=1)
    scan = (up < 0) & (down > 0)
    inside = np.zeros(values.size, dtype=bool)
    for lo, hi in intervals:
        inside |= (values > lo) & (values < hi)
    near_edge = np.min([np.abs(values - edge) for iv in intervals for edge in iv], axis=0) < 1e-6
    np.testing.assert_array_equal(inside[~near_edge], scan[~near_edge])
    assert any(lo < Unified().vector()[column] < hi for lo, hi in intervals)


def test_on_the_delta3_boundary_the_upright_eigenvalues_touch_the_imaginary_axis():
    ((lo, _),) = pendulum.admissible_intervals("k2")
    eig = pendulum.eigenvalues("up", params=Params(), controller=Unified(k2=lo))
    assert abs(eig.real.max()) < 1e-7
    assert np.abs(eig[np.argmax(eig.real)].imag) > 0.1  # a pair +-j w, not a root at 0
    assert not pendulum.is_admissible(params=Params(), controller=Unified(k2=lo * (1 - 1e-6)))
    assert pendulum.is_admissible(params=Params(), controller=Unified(k2=lo * (1 + 1e-6)))


def test_k1_zero_puts_a_root_exactly_at_the_origin_and_is_not_admissible():
    gains = Unified(k1=0.0)  # a4 = 0 exactly
    result = pendulum.hurwitz(pendulum.charpoly("up", params=Params(), controller=gains))
    assert not result.stable and not result.unstable and result.first_failure == 4
    assert np.min(np.abs(pendulum.eigenvalues("up", params=Params(), controller=gains))) < 1e-9
    assert not pendulum.is_admissible(params=Params(), controller=gains)


def test_k3_equal_to_beta_zeroes_a3_and_makes_delta3_negative():
    gains = Unified(k3=Params().beta)  # a3 = 0 exactly, so Delta3 = -a1^2 a4 < 0
    result = pendulum.hurwitz(pendulum.charpoly("up", params=Params(), controller=gains))
    assert result.unstable and result.first_failure == 3
    assert pendulum.eigenvalues("up", params=Params(), controller=gains).real.max() > 0


def test_zero_gains_leave_the_upright_equilibrium_unstable():
    zero = np.zeros(6)
    assert pendulum.eigenvalues("up", params=Params(), gains=zero).real.max() > 0
    assert pendulum.hurwitz(pendulum.charpoly("up", params=Params(), gains=zero)).unstable
    assert not pendulum.is_admissible(params=Params(), gains=zero)


def test_negative_k1_makes_the_upright_equilibrium_unstable_by_descartes(rng):
    gains = random_gains(rng, 1000)
    gains[:, 0] = -rng.uniform(1e-3, 20, 1000)
    coeffs = pendulum.charpoly("up", params=Params(), gains=gains)
    assert np.all(pendulum.descartes(coeffs).proves_positive_root)
    assert np.all(pendulum.eigenvalues("up", params=Params(), gains=gains).real.max(axis=1) > 0)
    assert not pendulum.is_admissible(params=Params(), gains=gains).any()


@pytest.mark.parametrize(
    "call",
    [
        lambda bad: pendulum.linearize("up", params=Params(), gains=bad),
        lambda bad: pendulum.charpoly("down", params=Params(), gains=bad),
        lambda bad: pendulum.is_admissible(params=Params(), gains=bad),
        lambda bad: pendulum.linearize(np.array([0, np.nan, 0, 0]), params=Params(), controller=Unified()),
    ],
)
def test_nan_gains_or_states_raise_a_clear_value_error(call):
    with pytest.raises(ValueError, match="NaN"):
        call(np.array([2, np.nan, 6, 60.0]))


@pytest.mark.parametrize(
    "bad, match",
    [
        ("sideways", "equilibrium must be"),
        (np.zeros(3), r"shape \(4,\)"),
    ],
)
def test_bad_equilibrium_raises_value_error(bad, match):
    with pytest.raises(ValueError, match=match):
        pendulum.linearize(bad)


def test_badly_shaped_gains_raise_value_error():
    with pytest.raises(ValueError, match="gains must have shape"):
        pendulum.charpoly("up", params=Params(), gains=np.ones((3, 7)))
    with pytest.raises(TypeError, match=r"params must be a pendulum\.Params"):
        pendulum.is_admissible(params={"M": 1}, controller=Unified())
    with pytest.raises(ValueError, match="gain must be one of"):
        pendulum.admissible_intervals("c")


def test_closed_form_k2_bound_of_the_readme_is_the_exact_lower_edge(rng):
    # k2 > (M+m) g + k1 k4/(k3-beta) + g D (k3-beta)/(l m k4 - (J + m l^2)(k3-beta)), D = J(M+m) + M m l^2,
    # derived by hand from Delta3 = a1 a2 a3 - a3^2 - a1^2 a4 (a2 is the only coefficient with k2)
    for _ in range(50):
        M, m, l, g, beta, J = random_plants(rng, 1)[0]
        params = Params(M=M, m=m, l=l, g=g, beta=beta, J=J)
        k1, k3 = rng.uniform(0.1, 20), beta + rng.uniform(0.1, 20)
        k4 = (J + m * l**2) * (k3 - beta) / (m * l) + rng.uniform(0.1, 100)  # a1 > 0
        D = J * (M + m) + M * m * l**2
        bound = (M + m) * g + k1 * k4 / (k3 - beta) + g * D * (k3 - beta) / (l * m * k4 - (J + m * l**2) * (k3 - beta))
        ((lo, hi),) = pendulum.admissible_intervals("k2", params=params, controller=Unified(k1=k1, k3=k3, k4=k4))
        assert lo == pytest.approx(bound, rel=1e-9) and hi == np.inf


def test_the_fused_compiled_verdict_equals_the_eigenvalues_and_is_exact_on_the_boundary(rng):
    from pendulum.stability._verdict import NO, UNSURE, verdict_codes

    gains = random_gains(rng, 20_000)
    gains[:50, 0] = 0.0  # k1 = 0: a root exactly at 0, never admissible
    gains[50:100, 2] = Params().beta  # k3 = beta: a3 = 0 exactly, so Delta3 = -a1^2 a4 < 0: certainly unstable
    codes = verdict_codes("unified", gains, gains[0], Params().vector())
    assert codes is not None
    assert (codes[:50] == UNSURE).all()  # Delta4 = a4 Delta3 = 0: sent to the exact count, not decided in float
    assert (codes[50:100] == NO).all()
    four = verdict_codes("unified", gains[:, :4], gains[0], Params().vector())  # c, x_ref filled from the base
    np.testing.assert_array_equal(four, codes)
    admissible = pendulum.is_admissible(gains)
    assert not admissible[:100].any()
    max_real = reference_max_real("up", gains, Params().vector()[None])
    clear = np.abs(max_real) > 1e-7
    np.testing.assert_array_equal(admissible[clear], max_real[clear] < 0)
