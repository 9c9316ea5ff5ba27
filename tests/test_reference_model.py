"""The test suite's one hand-written model (tests/reference_model.py) against the paper's other printed form.

tests/reference_model.py solves eqs. (1)-(2) as the 2x2 system D qddot = r.  The paper also prints the
solved state-space form, eq. (4), for J = m l^2 / 3; it is written here again from the page, with the
one misprint docs/findings.rst documents (the 4/3 multiplies u - beta xdot, not u alone), and the
model's plain-float forms, which SciPy's long reference runs use, are held against its batched form.
"""

import math

import numpy as np

from tests import reference_model as ref


def printed_eq4(state, u, params):
    """d(state)/dt of eq. (4) with a = 1/(M + m), J = m l^2 / 3, and the cart friction as derived (- 4/3 beta x3)."""
    _, x2, x3, x4 = state
    M, m, l, g, beta, _ = params
    a = 1.0 / (M + m)
    sin, cos, sin2 = math.sin(x2), math.cos(x2), math.sin(2 * x2)
    den3 = 4 / 3 - a * m * cos**2
    den4 = 4 / 3 * l - l * a * m * cos**2
    x3dot = a * (4 / 3 * m * l * x4**2 * sin - 0.5 * m * g * sin2 - 4 / 3 * beta * x3) / den3 + 4 / 3 * a / den3 * u
    x4dot = (g * sin - l / 2 * a * m * x4**2 * sin2 + a * beta * x3 * cos) / den4 - a * cos / den4 * u
    return [x3, x4, x3dot, x4dot]


def rod_plants(rng, n):
    """Random plants with the rod of eq. (4): J = m l^2 / 3."""
    plants = ref.random_params(rng, n)
    plants[:, 5] = plants[:, 1] * plants[:, 2] ** 2 / 3
    return plants


def test_the_model_is_the_papers_state_space_form_eq_4_for_a_uniform_rod(rng):
    plants, states, forces = rod_plants(rng, 200), ref.random_states(rng, 200), rng.uniform(-100, 100, 200)
    expected = [printed_eq4(s, u, p) for s, u, p in zip(states, forces, plants, strict=True)]
    np.testing.assert_allclose(ref.open_loop(states, forces, plants), expected, rtol=1e-10, atol=1e-10)


def test_the_plain_float_accelerations_equal_the_mass_matrix_solve(rng):
    plants, states, forces = ref.random_params(rng, 50), ref.random_states(rng, 50), rng.uniform(-100, 100, 50)
    expected = ref.accelerations(states, forces, plants)
    scalar = [ref.scalar_accelerations(s, u, tuple(p)) for s, u, p in zip(states, forces, plants, strict=True)]
    np.testing.assert_allclose(scalar, expected, rtol=1e-12, atol=1e-12)


def test_the_plain_float_closed_loop_is_law_9_on_the_model_and_clips_the_force(rng):
    plants, gains, states = ref.random_params(rng, 50), ref.random_gains(rng, 50), ref.random_states(rng, 50)
    expected = ref.closed_loop(states, gains, plants)
    scalar = [ref.scalar_closed_loop(p, k)(0.0, s) for p, k, s in zip(plants, gains, states, strict=True)]
    np.testing.assert_allclose(scalar, expected, rtol=1e-12, atol=1e-12)
    u_max = 5.0
    clipped = np.clip(ref.unified_force(states, gains), -u_max, u_max)
    expected = ref.open_loop(states, clipped, plants)
    scalar = [ref.scalar_closed_loop(p, k, u_max)(0.0, s) for p, k, s in zip(plants, gains, states, strict=True)]
    np.testing.assert_allclose(scalar, expected, rtol=1e-12, atol=1e-12)


def test_the_pfl_force_gives_the_commanded_cart_acceleration(rng):
    plants, states, commanded = ref.random_params(rng, 100), ref.random_states(rng, 100), rng.uniform(-50, 50, 100)
    rows = zip(states, commanded, plants, strict=True)
    force = [ref.scalar_force_for_cart_acceleration(s, a, tuple(p)) for s, a, p in rows]
    np.testing.assert_allclose(ref.accelerations(states, force, plants)[:, 0], commanded, rtol=1e-10, atol=1e-10)


def test_the_jacobians_at_upright_are_the_hand_linearisation_of_eq_4():
    # About theta = 0, with a / (4/3 - a m) = 3 / (4 M + m), eq. (4) is linear in (theta, xdot, u) as below.
    M, m, l, g, beta = 1.3, 0.7, 0.45, 9.81, 0.2
    plant = np.array([M, m, l, g, beta, m * l**2 / 3])
    A, B = ref.open_loop_jacobians(np.zeros(4), plant)
    den = 4 * M + m
    expected_A = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [0, -3 * m * g / den, -4 * beta / den, 0],
            [0, 3 * g * (M + m) / (l * den), 3 * beta / (l * den), 0],
        ]
    )
    np.testing.assert_allclose(A, expected_A, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(B, [0, 0, 4 / den, -3 / (l * den)], rtol=1e-12)
