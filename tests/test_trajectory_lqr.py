"""Time-varying LQR along an optimal swing-up (issue 20, item 3): the Riccati solution against closed forms and
an independent SciPy integration of the hand-written model, the nominal against an independent integration,
and the closed loop on the paper's cart-pole, with and without a 20 % model error."""

from functools import cache

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError, InputTypeError
from pendulum.optimal import OptimalTrajectory, TrajectoryLQR, swing_up
from tests import reference_model

U_MAX, X_MAX = 20.0, 0.5
HANGING = np.array([0.0, np.pi, 0.0, 0.0])
# Weights for the runs with a model error: the identity weighs the cart's position too little for a 0.5 m
# track (a heavier pendulum with Q = I, R = 1 leaves the track in the catch, at 2.0 s).
Q_ROBUST, R_ROBUST = [100.0, 100.0, 1.0, 1.0], 0.1


@cache
def least_time() -> OptimalTrajectory:
    """The least-time swing-up of the paper's plant at |u| <= 20 N on a +-0.5 m track (about 1.05 s)."""
    return swing_up(u_max=U_MAX, x_max=X_MAX, intervals=60)


@cache
def with_margin() -> OptimalTrajectory:
    """The same at 0.9 u_max and 0.8 x_max: the tracker keeps 2 N and 0.1 m for its corrections."""
    return swing_up(u_max=0.9 * U_MAX, x_max=0.8 * X_MAX, intervals=60)


@cache
def tracker() -> TrajectoryLQR:
    return TrajectoryLQR(least_time())


def at_rest_upright(T: float = 1.0, intervals: int = 10) -> OptimalTrajectory:
    """A 'trajectory' that stays upright at rest, u = 0: A and B are constant along it."""
    owner = pendulum.plant("cartpole")
    return OptimalTrajectory(
        plant=owner, params=pendulum.Params(), objective="time", transcription="radau",
        times=np.linspace(0.0, T, intervals + 1), states=np.zeros((intervals + 1, 4)), inputs=np.zeros(intervals),
        value=T, u_max=U_MAX, x_max=None, coordinate=0,
    )  # fmt: skip


def complex_step_jacobians(x, u, p, h=1e-30):
    """d(open_loop)/dx and d(open_loop)/du of the hand-written model at (x, u), by complex step."""
    A = np.empty((4, 4))
    for j in range(4):
        step = np.zeros(4, dtype=complex)
        step[j] = 1j * h
        A[:, j] = reference_model.open_loop((x + step)[None], np.array([u + 0j]), p[None])[0].imag / h
    B = reference_model.open_loop(x[None].astype(complex), np.array([u + 1j * h]), p[None])[0].imag / h
    return A, B.reshape(4, 1)


@cache
def reference_riccati():
    """P(t) of the least-time swing-up by SciPy (DOP853, rtol 1e-11) on the hand-written model: per interval
    the state from the transcribed start, then P backwards with complex-step Jacobians, from the catch's P."""
    best, lqr = least_time(), tracker().catch
    p = best.params.vector()
    Q, R = np.eye(4), 1.0
    P_end = np.array(lqr.P)
    checks = {}
    for k in reversed(range(best.inputs.size)):
        t0, t1, u = best.times[k], best.times[k + 1], float(best.inputs[k])
        path = solve_ivp(
            lambda t, x, u=u: reference_model.open_loop(x[None], np.array([u]), p[None])[0], (t0, t1),
            best.states[k], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True,
        ).sol  # fmt: skip

        def riccati(t, flat, path=path, u=u):
            A, B = complex_step_jacobians(path(t), u, p)
            P = flat.reshape(4, 4)
            return -(A.T @ P + P @ A - P @ B @ B.T @ P / R + Q).ravel()

        # a grid point of the tracker (the middle) and a point between its grid points (its Hermite interpolant)
        mid, between = 0.5 * (t0 + t1), t0 + 0.37 * (t1 - t0)
        back = solve_ivp(
            riccati, (t1, t0), P_end.ravel(), method="DOP853", rtol=1e-11, atol=1e-9, t_eval=[mid, between, t0]
        )
        checks[mid], checks[between], checks[t0] = (back.y[:, i].reshape(4, 4) for i in range(3))
        checks[f"x{k}"] = (mid, path(mid))
        P_end = checks[t0]
    return checks


# -- the Riccati solution -----------------------------------------------------------------------------------


def test_riccati_solution_at_t_final_is_the_catch_lqr_p():
    lqr = tracker()
    catch = pendulum.LQR(params=pendulum.Params())
    assert np.allclose(lqr.riccati(lqr.t_final), catch.P, rtol=1e-12, atol=0)
    assert np.allclose(lqr.riccati(lqr.t_final - 1e-9), catch.P, rtol=1e-6)  # continuous at the hand-over
    assert np.allclose(lqr.gain(lqr.t_final), catch.K, rtol=1e-12)


def test_riccati_solution_stays_at_the_algebraic_one_along_the_upright_at_rest():
    lqr = TrajectoryLQR(at_rest_upright())
    P_are = scipy.linalg.solve_continuous_are(*pendulum.plant("cartpole").linearize("up"), np.eye(4), np.eye(1))
    for t in (0.0, 0.333, 0.5, 0.97):
        assert np.allclose(lqr.riccati(t), P_are, rtol=1e-7, atol=1e-8)
        assert np.allclose(lqr.gain(t), lqr.catch.K, rtol=1e-7)


def test_riccati_solution_from_another_qf_matches_the_hamiltonian_exponential():
    # frozen A, B: [X; Y](t) = expm(H (t - t_f)) [I; Qf], P = Y X^-1, with H the Hamiltonian matrix
    A, B = pendulum.plant("cartpole").linearize("up")
    Q, R, Qf = np.diag([10.0, 1.0, 1.0, 1.0]), 0.5, np.diag([2.0, 0.0, 3.0, 0.0])
    lqr = TrajectoryLQR(at_rest_upright(T=0.6, intervals=6), Q=Q, R=R, Qf=Qf)
    H = np.block([[A, -B @ B.T / R], [-Q, -A.T]])
    for t in (0.0, 0.17, 0.45, 0.599):
        XY = scipy.linalg.expm(H * (t - 0.6)) @ np.vstack([np.eye(4), Qf])
        P = np.linalg.solve(XY[:4].T, XY[4:].T).T
        assert np.allclose(lqr.riccati(t), P, rtol=1e-7, atol=1e-7 * np.abs(P).max())


def test_riccati_solution_along_the_swing_up_matches_scipy_on_the_hand_written_model():
    lqr, reference = tracker(), reference_riccati()
    worst = 0.0
    for t, P in reference.items():
        if isinstance(t, str):
            continue
        worst = max(worst, np.abs(lqr.riccati(t) - P).max() / np.abs(P).max())
    assert worst < 1e-6


def test_nominal_between_nodes_is_the_response_to_the_held_input():
    lqr, reference = tracker(), reference_riccati()
    for key, (t, x) in ((k, v) for k, v in reference.items() if isinstance(k, str)):
        x_nom, u_nom = lqr.nominal(t)
        assert np.abs(x_nom - x).max() < 1e-7, key
        assert u_nom == least_time().u(t)


# -- the closed loop ----------------------------------------------------------------------------------------


def swing(controller: TrajectoryLQR, params=None, sample_time: float = 0.005, x0=HANGING, tail=4.0, **tolerances):
    """A sampled run from ``x0`` to ``tail`` seconds past the end of the plan (the catch's time to settle)."""
    params = pendulum.Params() if params is None else params
    return pendulum.simulate(
        x0, controller.t_final + tail, params=params, controller=controller, sample_time=sample_time,
        u_max=U_MAX, x_max=X_MAX, **tolerances,
    )  # fmt: skip


def assert_swings_up_within_limits(run):
    assert run.status == "converged", run.message
    assert np.abs(run.u).max() <= U_MAX + 1e-12
    assert np.abs(run.states[:, 0]).max() <= X_MAX  # (else the run would have stopped "off-track")


def test_swings_up_and_balances_the_paper_plant_within_the_limits():
    run = swing(tracker())
    assert_swings_up_within_limits(run)
    assert run.info["samples"] == int(np.floor(run.t[-1] / 0.005 * (1 + 1e-12))) + 1


@pytest.mark.parametrize("error", [{"m": 1.2}, {"l": 1.2 * 0.3}], ids=["m+20%", "l+20%"])
def test_swings_up_a_plant_20_percent_off_the_model_with_a_margin_in_the_plan(error):
    # built on the nominal params; the plant 20 % heavier, or 20 % longer (J = m l^2 / 3 follows l)
    controller = TrajectoryLQR(with_margin(), Q=Q_ROBUST, R=R_ROBUST)
    run = swing(controller, params=pendulum.Params(**error), sample_time=0.002)
    assert_swings_up_within_limits(run)


def test_heavier_pendulum_swings_up_along_the_least_time_plan_itself():
    controller = TrajectoryLQR(least_time(), Q=Q_ROBUST, R=R_ROBUST)
    assert_swings_up_within_limits(swing(controller, params=pendulum.Params(m=1.2)))


@pytest.mark.xfail(strict=True, reason="no margin: a 20 % longer pendulum lags the least-time plan, the cart leaves")
def test_longer_pendulum_swings_up_along_the_least_time_plan_with_default_weights():
    # the longer plant's own least-time swing-up needs 1.15 s and x in [-0.35, 0.47]: the least-time plan of
    # the model (1.05 s, x in [-0.29, 0.39]) leaves it neither the time nor the track
    assert_swings_up_within_limits(swing(tracker(), params=pendulum.Params(l=0.36), sample_time=0.002))


def test_run_started_on_the_nominal_tracks_it_to_the_transcription_error():
    # Samples on the interval ends (4 per interval): the held input is the nominal's exactly, so the deviation
    # is the transcription's jump at each node (verify(): ~1e-6 here) and CVODES' local error, both fed through
    # the closed loop.  At the default tolerances the local errors alone grow to ~6e-4 along the swing (its
    # unstable modes amplify them); at 1e-11 the deviation is the jumps': 1e-5 is ten times them.
    best, lqr = least_time(), tracker()
    tight = {"rtol": 1e-11, "atol": 1e-11}
    dt = best.t_final / best.inputs.size / 4
    run = swing(lqr, sample_time=dt, x0=best.states[0], tail=0.05, **tight)  # only the plan is compared
    during = run.t <= best.t_final
    nominal = np.array([lqr.nominal(t)[0] for t in run.t[during]])
    aligned = np.abs(run.states[during] - nominal).max()
    assert aligned < 1e-5, aligned
    assert best.verify()["max_state_deviation"] < 1e-5
    # a sample time not on the nodes holds the input past a switch: a larger deviation, that the feedback bounds
    off = swing(lqr, sample_time=0.005, x0=best.states[0], tail=0.05, **tight)
    during = off.t <= best.t_final
    nominal = np.array([lqr.nominal(t)[0] for t in off.t[during]])
    assert 10 * aligned < np.abs(off.states[during] - nominal).max() < 0.5


def test_sample_is_the_catch_after_t_final_with_the_angle_wrapped():
    lqr = tracker()
    state = np.array([0.05, 0.02 + 2 * np.pi, -0.1, 0.3])
    assert lqr.sample(lqr.t_final + 1.0, state) == pytest.approx(lqr.catch.force(state - [0, 2 * np.pi, 0, 0]))


def test_attributes_of_a_sampled_controller():
    lqr = tracker()
    assert isinstance(lqr, pendulum.model.SampledController)
    assert lqr.name == "trajectory_lqr" and lqr.x_ref == pytest.approx(0.0, abs=1e-12)
    assert lqr.plant is least_time().plant and lqr.trajectory is least_time()
    assert lqr.gain(0.4).shape == (1, 4)


# -- validation ---------------------------------------------------------------------------------------------


def test_a_trajectory_that_is_not_an_optimal_trajectory_is_a_type_error_naming_it():
    with pytest.raises(InputTypeError, match="trajectory must be"):
        TrajectoryLQR(np.zeros((10, 4)))


@pytest.mark.parametrize(
    ("weights", "match"),
    [({"Q": np.eye(3)}, "Q must be"), ({"Q": -np.eye(4)}, "Q must be positive"), ({"R": 0.0}, "R must be positive"),
     ({"Qf": [1, 2]}, "Qf must be"), ({"R": [1.0, 2.0]}, "TrajectoryLQR.R")],
)  # fmt: skip
def test_bad_weights_are_input_errors_naming_them(weights, match):
    with pytest.raises(InputError, match=match):
        TrajectoryLQR(at_rest_upright(), **weights)


def test_a_catch_that_is_not_an_lqr_is_a_type_error_naming_it():
    with pytest.raises(InputTypeError, match="catch must be"):
        TrajectoryLQR(at_rest_upright(), catch=pendulum.Unified())
