"""The controller seam: a law written only here goes through every simulator with no runtime change.

A linear state feedback ``u = -K (x - x*)`` about upright, with K placed on the open-loop
linearisation that derive/ emitted, is given as a ``casadi.Function`` and wrapped in
``pendulum.CasadiController``.  It runs single (CVODES, RK4) and batched (compiled C, numpy
fallback), and each run matches an independent SciPy integration of the same closed loop built from
tests/reference_model.py (the printed eqs. (1)-(2)).
"""

import functools

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import place_poles

import pendulum
from tests import reference_model as ref

PLANT = pendulum.Params()
POLES = np.array([-2.0, -3.0, -4.0, -5.0])
X_REF = 0.5


@pytest.fixture(scope="module")
def gain_vector() -> np.ndarray:
    A, B = pendulum.open_loop_linearization("up", params=PLANT)
    K = place_poles(A, B, POLES).gain_matrix[0]
    return np.append(K, X_REF)


def linear_feedback(u_max: float | None = None) -> ca.Function:
    """u = -K (x - [x_ref, 0, 0, 0]), optionally clipped to |u| <= u_max; gains [K (4), x_ref]."""
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 5), ca.SX.sym("params", 6)
    error = state - ca.vertcat(gains[4], 0, 0, 0)
    u = -ca.dot(gains[:4], error)
    if u_max is not None:
        u = ca.if_else(u > u_max, u_max, ca.if_else(u < -u_max, -u_max, u))
    return ca.Function("linear_feedback", [state, gains, params], [u])


def controller(gains, u_max=None) -> pendulum.CasadiController:
    return pendulum.CasadiController(linear_feedback(u_max), gains, gain_names=("Kx", "Kth", "Kxd", "Kthd", "x_ref"))


def scipy_reference(x0, gains, t, u_max=None):
    """DOP853 at 1e-12 on the reference model; with u_max, the kinks |u| = u_max are located as events
    and the integration restarts there, so that no step straddles a switch of np.clip.  Each run is
    integrated once per process (the tests ask for the same ones more than once)."""
    states = _scipy_reference(tuple(np.ravel(x0).tolist()), tuple(np.ravel(gains).tolist()), tuple(t.tolist()), u_max)
    return states.copy()


@functools.cache
def _scipy_reference(x0, gains, t, u_max):
    t = np.array(t)
    K, x_ref = np.array(gains[:4]), gains[4]
    plant = tuple(PLANT.vector().tolist())

    def force(s):
        u = -K @ (s - [x_ref, 0.0, 0.0, 0.0])
        return u if u_max is None else np.clip(u, -u_max, u_max)

    def rhs(_t, s):
        return [s[2], s[3], *ref.scalar_accelerations(s, float(force(s)), plant)]

    events = []
    if u_max is not None:
        for level in (u_max, -u_max):
            event = lambda _t, s, level=level: -K @ (s - [x_ref, 0.0, 0.0, 0.0]) - level  # noqa: E731
            event.terminal = True
            events.append(event)
    out, start, state = [], t[0], np.asarray(x0, dtype=float)
    while True:
        grid = t[(t >= start) & (t <= t[-1])]
        solution = solve_ivp(
            rhs,
            (start, t[-1]),
            state,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            t_eval=grid,
            events=events or None,
            dense_output=True,
        )
        assert solution.success
        if solution.status == 0:
            out.append(solution.y.T)
            break
        stop = solution.t_events[0].tolist() + solution.t_events[1].tolist()
        stop = min(stop)
        out.append(solution.sol(t[(t >= start) & (t < stop)]).T)
        start, state = stop + 1e-12, solution.sol(stop + 1e-12)  # just past the kink
    states = np.concatenate([o for o in out if o.size], axis=0)
    assert states.shape == (t.size, 4)
    return states


X0 = np.array([[0.0, 0.2, 0.0, 0.0], [0.3, -0.1, 0.2, 0.5], [-0.2, 0.05, -0.3, 0.0]])
T = np.linspace(0.0, 3.0, 31)


def test_the_placed_poles_are_the_eigenvalues_of_the_composed_closed_loop(gain_vector):
    eig = pendulum.eigenvalues([X_REF, 0.0, 0.0, 0.0], controller=controller(gain_vector))
    np.testing.assert_allclose(np.sort(eig.real), np.sort(POLES), rtol=1e-8)
    np.testing.assert_allclose(eig.imag, 0.0, atol=1e-8)


@pytest.mark.parametrize(
    "method, options, tol", [("cvodes", dict(rtol=1e-11, atol=1e-11), 1e-8), ("rk4", dict(dt=1e-3), 1e-8)]
)
def test_single_runs_match_scipy(gain_vector, method, options, tol):
    for x0 in X0:
        traj = pendulum.simulate(x0, 3.0, controller=controller(gain_vector), method=method, n_points=31, **options)
        np.testing.assert_allclose(traj.states, scipy_reference(x0, gain_vector, T), rtol=0, atol=tol)
        np.testing.assert_allclose(traj.u, -(traj.states - [X_REF, 0, 0, 0]) @ gain_vector[:4], atol=1e-12)
    assert traj.metrics().final_x_error == pytest.approx(traj.states[-1, 0] - X_REF)


@pytest.mark.parametrize("method", ["rk4", "rk4-numpy", "auto"])
def test_batches_match_scipy_and_take_per_run_gains(gain_vector, method):
    slower = np.append(place_poles(*_ab(), [-1.0, -1.5, -2.0, -2.5]).gain_matrix[0], -0.3)
    gains = np.stack([gain_vector, slower, gain_vector])
    options = {} if method.startswith("rk4") else {"rtol": 1e-10, "atol": 1e-10}
    result = pendulum.simulate_batch(
        X0, 3.0, controller=controller(gain_vector), gains=gains, n_points=31, method=method, **options
    )
    assert result.method == method
    for i in range(3):
        np.testing.assert_allclose(result.states[i], scipy_reference(X0[i], gains[i], T), rtol=0, atol=1e-8)
    np.testing.assert_array_equal(result.x_ref, [X_REF, -0.3, X_REF])
    assert result.trajectory(1).controller.x_ref == -0.3


def _ab():
    A, B = pendulum.open_loop_linearization("up", params=PLANT)
    return A, B


def test_a_saturated_switching_law_integrates_like_scipy_with_clip(gain_vector):
    x0 = np.array([0.0, 0.3, 0.0, 0.0])  # starts saturated: |u(x0)| = 14.2 N > u_max
    u_max = 10.0
    assert abs(gain_vector[:4] @ (x0 - [X_REF, 0, 0, 0])) > u_max
    traj = pendulum.simulate(
        x0, 3.0, controller=controller(gain_vector, u_max=u_max), rtol=1e-11, atol=1e-11, n_points=31
    )
    reference = scipy_reference(x0, gain_vector, T, u_max=u_max)
    np.testing.assert_allclose(traj.states, reference, rtol=0, atol=1e-7)
    assert np.abs(traj.u).max() == pytest.approx(u_max)
    assert abs(reference[-1, 1]) < 0.05  # the saturated law still catches the pendulum
    batch = pendulum.simulate_batch(x0, 3.0, controller=controller(gain_vector, u_max=u_max), n_points=31)
    np.testing.assert_allclose(batch.states[0], reference, rtol=0, atol=1e-5)


def test_closed_form_analysis_says_it_does_not_apply_to_a_user_law(gain_vector):
    with pytest.raises(ValueError, match="has none"):
        pendulum.is_admissible(controller=controller(gain_vector))
    with pytest.raises(ValueError, match="has none"):
        pendulum.linearize("up", controller=controller(gain_vector))


_X = ca.SX.sym("x", 4)


@pytest.mark.parametrize(
    ("function", "gains", "message"),
    [
        ("not a function", [1.0], "function must be a casadi.Function"),
        (ca.Function("f", [_X], [_X[0]]), [1.0], "must map \\(state, gains, params\\)"),
        (linear_feedback(), [1.0, 2.0], "gains must be 5 numbers"),
        (linear_feedback(), [1.0, 2.0, 3.0, 4.0, np.nan], "NaN"),
    ],
)
def test_a_bad_user_law_is_rejected_with_a_message(function, gains, message):
    with pytest.raises((TypeError, ValueError), match=message):
        pendulum.CasadiController(function, gains)


def test_an_mx_law_is_expanded_and_simulates_like_its_sx_twin(gain_vector):
    state, gains, params = ca.MX.sym("state", 4), ca.MX.sym("gains", 5), ca.MX.sym("params", 6)
    mx_law = ca.Function("mx_feedback", [state, gains, params], [linear_feedback()(state, gains, params)])
    mx = pendulum.simulate(X0[1], 1.0, controller=pendulum.CasadiController(mx_law, gain_vector), n_points=11)
    sx = pendulum.simulate(X0[1], 1.0, controller=controller(gain_vector), n_points=11)
    np.testing.assert_allclose(mx.states, sx.states, rtol=0, atol=1e-12)


def test_a_force_limit_in_the_composed_loop_clips_the_force_and_compiles():
    from pendulum.model import closed_loop_of, evaluate_function
    from pendulum.simulation import find_compiler, rk4_compiled, rk4_graph

    loop = closed_loop_of(pendulum.Unified(), u_max=10.0)
    assert loop.key.isidentifier() or loop.key.isalnum()  # it names compiled C
    states = np.array([[0.01, np.pi, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, -0.5, 0.0, 0.0]])
    (u,) = evaluate_function(loop.force, states, pendulum.Unified().vector(), PLANT.vector())
    free = ref.unified_force(states, pendulum.Unified().vector())  # law (9), tests/reference_model.py
    np.testing.assert_allclose(u[:, 0], np.clip(free, -10.0, 10.0), atol=1e-12)
    args = (states[1], pendulum.Unified().vector(), PLANT.vector(), 1e-3)
    compiled = np.array(rk4_compiled(loop, 10, 2, find_compiler())(*args))
    np.testing.assert_allclose(compiled, np.array(rk4_graph(loop, 10, 2)(*args)), rtol=0, atol=1e-14)


def test_a_force_limit_in_simulate_and_simulate_batch_is_the_saturated_law():
    # u_max far above every force of the run changes nothing; a small one clips u (checked against
    # law (9) of tests/reference_model.py) and no longer swings the pendulum up from hanging.
    x0 = [0.01, np.pi, 0.0, 0.0]
    free = pendulum.simulate(x0, 5.0, n_points=501)
    assert pendulum.simulate(x0, 5.0, n_points=501, u_max=1e6).states.tolist() == free.states.tolist()
    weak = pendulum.simulate(x0, 5.0, n_points=501, u_max=2.0)
    np.testing.assert_allclose(weak.u, np.clip(ref.unified_force(weak.states, pendulum.Unified().vector()), -2, 2))
    assert weak.u_max == 2.0 and np.isnan(weak.metrics().swing_up_time)
    for method in ("rk4", "dopri5"):
        batch = pendulum.simulate_batch([x0, [0.0, 0.2, 0.0, 0.0]], 5.0, n_points=51, u_max=2.0, method=method)
        assert np.abs(batch.u).max() <= 2.0 + 1e-12 and batch.trajectory(0).u_max == 2.0
    with pytest.raises(ValueError, match=r"simulate\.u_max must be a positive finite force in N, got 0\.0"):
        pendulum.simulate(x0, 1.0, u_max=0.0)
