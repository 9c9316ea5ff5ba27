"""The generated CasADi Functions and the composed closed loop against an independent numpy model.

The reference is tests/reference_model.py, written from the printed eqs. (1)-(2) and law (9).
"""

import numpy as np
import pytest

import pendulum
from pendulum.model import closed_loop_of, evaluate, evaluate_function, numpy_expressions
from tests import reference_model as ref

N = 1000


def assert_close_relative(actual, expected, rtol):
    """|actual - expected| <= rtol * scale, scale the largest magnitude in that row's terms."""
    scale = np.maximum(np.abs(expected), 1.0)
    err = np.abs(actual - expected) / scale
    assert err.max() <= rtol, f"max relative error {err.max():.3e} > {rtol:g}"


@pytest.fixture
def batch(rng):
    return ref.random_states(rng, N), rng.uniform(-50, 50, N), ref.random_gains(rng, N), ref.random_params(rng, N)


def test_open_loop_dynamics_match_hand_written_model_at_1000_points(batch):
    states, forces, _, params = batch
    (generated,) = evaluate("f", states, forces[:, None], params)
    assert_close_relative(generated, ref.open_loop(states, forces, params), 1e-12)


LOOP = closed_loop_of(pendulum.Unified())


def test_composed_closed_loop_matches_hand_written_model_at_1000_points(batch):
    states, _, gains, params = batch
    (generated,) = evaluate_function(LOOP.rhs, states, gains, params)
    assert_close_relative(generated, ref.closed_loop(states, gains, params), 1e-12)


def test_numpy_composition_of_the_closed_loop_equals_the_casadi_one(batch):
    states, _, gains, params = batch
    (casadi_values,) = evaluate_function(LOOP.rhs, states, gains, params)
    numpy_values = np.column_stack(np.broadcast_arrays(*LOOP.numpy_rhs(states.T, gains.T, params.T)))
    np.testing.assert_allclose(numpy_values, casadi_values, rtol=1e-13, atol=1e-11)


def test_control_law_matches_equation_9(batch):
    states, _, gains, params = batch
    (generated,) = evaluate("u_unified", states, gains, params)
    assert_close_relative(generated[:, 0], ref.unified_force(states, gains), 1e-13)
    (numpy_form,) = numpy_expressions("u_unified")(states.T, gains.T, params.T)[0]
    assert_close_relative(numpy_form, ref.unified_force(states, gains), 1e-13)


def test_closed_loop_jacobian_matches_complex_step_derivative(batch):
    states, _, gains, params = batch
    (generated,) = evaluate_function(LOOP.jacobian, states, gains, params)
    assert_close_relative(generated, ref.closed_loop_jacobian(states, gains, params), 1e-11)


@pytest.mark.parametrize("which, theta", [("up", 0.0), ("down", np.pi)])
def test_open_loop_linearisation_matches_complex_step_derivatives(batch, which, theta):
    _, _, _, params = batch
    at_rest = np.column_stack([np.zeros(N), np.full(N, theta), np.zeros(N), np.zeros(N)])
    (A,) = evaluate(f"A_open_{which}", params)
    (B,) = evaluate(f"B_open_{which}", params)
    h = 1e-30
    columns = []
    for j in range(4):
        step = np.zeros(4, dtype=complex)
        step[j] = 1j * h
        columns.append(ref.open_loop(at_rest + step, np.zeros(N), params).imag / h)
    assert_close_relative(A, np.stack(columns, axis=-1), 1e-11)
    assert_close_relative(B, ref.open_loop(at_rest.astype(complex), 1j * h * np.ones(N), params).imag / h, 1e-11)


@pytest.mark.parametrize("which, theta", [("up", 0.0), ("down", np.pi)])
def test_equilibrium_jacobians_are_the_general_jacobian_at_rest(batch, which, theta):
    _, _, gains, params = batch
    at_rest = np.column_stack([gains[:, 5], np.full(N, theta), np.zeros(N), np.zeros(N)])
    (A,) = evaluate(f"A_unified_{which}", gains, params)
    assert_close_relative(A, ref.closed_loop_jacobian(at_rest, gains, params), 1e-11)


@pytest.mark.parametrize("which", ["up", "down"])
def test_characteristic_polynomial_matches_numpy_poly_of_the_jacobian(batch, which):
    _, _, gains, params = batch
    (A,) = evaluate(f"A_unified_{which}", gains, params)
    (coeffs,) = evaluate(f"charpoly_unified_{which}", gains, params)
    expected = np.array([np.poly(a) for a in A])
    assert_close_relative(coeffs, expected, 1e-9)


@pytest.mark.parametrize("which", ["up", "down"])
def test_hurwitz_determinants_match_numeric_minors(batch, which):
    _, _, gains, params = batch
    (a,) = evaluate(f"charpoly_unified_{which}", gains, params)
    deltas = pendulum.stability.hurwitz_determinants(a)
    z = np.zeros(N)
    H = np.stack(
        [
            np.column_stack([a[:, 1], a[:, 3], z, z]),
            np.column_stack([a[:, 0], a[:, 2], a[:, 4], z]),
            np.column_stack([z, a[:, 1], a[:, 3], z]),
            np.column_stack([z, a[:, 0], a[:, 2], a[:, 4]]),
        ],
        axis=1,
    )
    minors = np.column_stack([np.linalg.det(H[:, :k, :k]) for k in range(1, 5)])
    assert_close_relative(deltas, minors, 1e-8)


def test_energy_matches_hand_written_formula(batch):
    states, _, _, params = batch
    (generated,) = evaluate("energy", states, params)
    assert_close_relative(generated[:, 0], ref.energy(states, params), 1e-13)


def test_energy_rate_matches_derivative_of_energy_along_the_flow(batch):
    states, forces, _, params = batch
    (rate,) = evaluate("energy_rate", states, forces[:, None], params)
    # Chain rule by complex step on the reference energy, along the reference flow.
    flow = ref.open_loop(states, forces, params)
    h = 1e-30
    chain = ref.energy(states + 1j * h * flow, params).imag / h
    assert_close_relative(rate[:, 0], chain, 1e-10)


def test_public_wrappers_accept_single_states_and_batches(batch):
    states, forces, _, _ = batch
    p = pendulum.Params()
    single = pendulum.dynamics(states[0], forces[0], params=p)
    assert single.shape == (4,)
    many = pendulum.dynamics(states[:5], forces[:5], params=p)
    assert many.shape == (5, 4)
    np.testing.assert_allclose(many[0], single, rtol=1e-15)
    assert pendulum.closed_loop_jacobian(states[:3]).shape == (3, 4, 4)
    assert pendulum.energy(states[:3]).shape == (3,)
    assert np.ndim(pendulum.energy(states[0])) == 0
    assert pendulum.control_force(states[:3]).shape == (3,)
