"""The paper's design claim (Section III-C, IV): with its gains, up is stable and down unstable."""

import numpy as np
import pytest

import pendulum
from pendulum.model import evaluate


def eigenvalues(which, *, params, controller):
    (A,) = evaluate(f"A_unified_{which}", controller.vector(), params.vector())
    return np.linalg.eigvals(A)


def test_papers_gains_make_upright_locally_asymptotically_stable():
    eig = eigenvalues("up", params=pendulum.Params(), controller=pendulum.Unified())
    assert eig.real.max() < 0


def test_papers_gains_make_hanging_position_unstable():
    eig = eigenvalues("down", params=pendulum.Params(), controller=pendulum.Unified())
    assert eig.real.max() > 0


def test_up_jacobian_equals_papers_A1_with_its_numbers():
    # Eq. (11), i = 1, typed from the paper with M = m = 1, l = 0.3 and the gains of Section IV.
    M, m, l, g = 1.0, 1.0, 0.3, 9.81
    k1, k2, k3, k4 = 2.0, 140.0, 6.0, 60.0
    a = 1 / (M + m)
    d = 4 * M + m
    A1 = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [4 * k1 / d, (4 * k2 - 3 * m * g) / d, 4 * k3 / d, 4 * k4 / d],
            [-3 * k1 / (l * d), (3 * g / a - 3 * k2) / (l * d), -3 * k3 / (l * d), -3 * k4 / (l * d)],
        ]
    )
    (A,) = evaluate("A_unified_up", pendulum.Unified().vector(), pendulum.Params(beta=0.0).vector())
    np.testing.assert_allclose(A, A1, rtol=1e-14, atol=1e-12)


def test_paper_friction_barely_moves_the_upright_eigenvalues():
    with_friction = np.sort_complex(eigenvalues("up", params=pendulum.Params(), controller=pendulum.Unified()))
    without = np.sort_complex(eigenvalues("up", params=pendulum.Params(beta=0.0), controller=pendulum.Unified()))
    np.testing.assert_allclose(with_friction, without, atol=1e-4)


@pytest.mark.parametrize("k1", [0.1, 2.0, 50.0])
def test_down_equilibrium_unstable_for_any_positive_k1(k1):
    # a4 of the down polynomial is -g k1 l m / det < 0: p(0) < 0 < p(inf) gives a positive real root.
    rng = np.random.default_rng(7)
    for _ in range(20):
        gains = pendulum.Unified(k1=k1, k2=rng.uniform(0, 300), k3=rng.uniform(0, 20), k4=rng.uniform(0, 100))
        eig = eigenvalues("down", params=pendulum.Params(), controller=gains)
        assert np.any((np.abs(eig.imag) < 1e-9) & (eig.real > 0))
