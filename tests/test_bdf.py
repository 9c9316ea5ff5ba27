"""Method "bdf": SciPy's variable-order BDF in compiled C, step by step against ``scipy.integrate.BDF``.

The reference is ``scipy.integrate.BDF`` stepped by hand (``solver.step()``) on the test's own right-hand
side, the hand-written model of tests/reference_model.py (eqs. (1)-(2) under law (9)), with that model's
Jacobian by complex-step differentiation (exact to rounding): neither the package's CasADi closed loop nor
its Jacobian enters the reference.

How close two BDF runs can be.  BDF chooses each step from error estimates of the size ``tol |y|``, which
carry the rounding ``eps |y|`` of the states: the step sizes, and so the times and states, of two
implementations that round differently drift apart by about ``eps / tol`` relative, however faithful both
are.  SciPy shows the same drift against itself: ``BDF`` on ``reference_model.closed_loop`` against ``BDF``
on ``reference_model.scalar_closed_loop`` (the same equations, rounded differently) differs by up to
2.6e-10 (case 1) and 5.1e-10 (the stiff law) in relative time at rtol = atol = 1e-6, and 7.1e-9 and 2.9e-8
at 1e-8, over 3 s.  So the times are compared to ``20 eps / tol`` relative and the states to ``100 eps / tol``
of ``1 + |y|`` (at 1e-4: 4.4e-11 and 2.2e-10); the number of steps, the order of every step and the counts
of evaluations and Jacobians are compared exactly.  Measured, the driver against SciPy over 3 s: relative
time 1.1e-11, 2.2e-10, 1.0e-8 (case 1 at 1e-4, 1e-6, 1e-8) and 8.9e-12, 5.2e-10, 7.1e-9 (the stiff law);
states 5.3e-11, 1.1e-9, 1.7e-8 and 1.7e-12, 3.0e-10, 2.5e-9 of ``1 + |y|``.
"""

import math
from functools import cache

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import BDF, solve_ivp

import pendulum
from pendulum.model import closed_loop_of
from pendulum.simulation import _adaptive as adaptive
from pendulum.simulation import find_compiler
from tests import reference_model as ref

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="the adaptive methods need a C compiler")

PLANT = pendulum.Params()
T_FINAL = 3.0
EPS = np.finfo(float).eps
SAMPLES = 4  # trace rows per accepted step in the dense-output test
# Case 1 (the swing-up from hanging, then the upright mode of -113 1/s), and gains ten times the paper's in k2
# and k4 (a fast mode near -1100 1/s: stiff from the start).
CASES = {
    "case1": (pendulum.Unified(), (0.01, math.pi, 0.0, 0.0)),
    "stiff": (pendulum.Unified(k1=2.0, k2=1400.0, k3=6.0, k4=600.0, c=3.0), (0.1, 0.3, 0.0, 0.0)),
}


def driver(case: str, tol: float, samples: int = 1) -> adaptive.OneRun:
    """The driver's "bdf" on a case to T_FINAL, with every accepted step traced (``samples`` rows each)."""
    law, x0 = CASES[case]
    return adaptive._run_one(
        closed_loop_of(law), find_compiler(), "bdf", np.array(x0), law.vector(), PLANT.vector(),
        np.array([T_FINAL]), tol, tol, 100_000, trace_capacity=100_000, trace_samples=samples,
    )  # fmt: skip


@cache
def scipy_bdf(case: str, tol: float):
    """SciPy's BDF stepped by hand on the reference model: per accepted step (t, y, the order it used), its
    dense output at theta = k / SAMPLES (k = 1 .. SAMPLES - 1), and the solver (for nfev and njev)."""
    law, x0 = CASES[case]
    gains, plant = law.vector(), PLANT.vector()
    solver = BDF(
        lambda _t, s: ref.closed_loop(s, gains, plant), 0.0, np.array(x0), T_FINAL, rtol=tol, atol=tol,
        jac=lambda _t, s: ref.closed_loop_jacobian(s, gains, plant),
    )  # fmt: skip
    steps, dense = [], []
    while solver.status == "running":
        order = solver.order  # the order of the step about to be taken (it changes after the step)
        t_old = solver.t
        solver.step()
        steps.append([solver.t, *solver.y, order])
        theta = np.arange(1, SAMPLES) / SAMPLES
        times = t_old + theta * (solver.t - t_old)
        dense.append(np.column_stack([times, solver.dense_output()(times).T]))
    assert solver.status == "finished"
    return np.array(steps), np.concatenate(dense), solver


@pytest.mark.parametrize("tol", [1e-4, 1e-6, 1e-8])
@pytest.mark.parametrize("case", list(CASES))
def test_bdf_takes_scipys_steps_with_scipys_orders_evaluations_and_jacobians(case, tol):
    ours = driver(case, tol)
    theirs, _, solver = scipy_bdf(case, tol)
    assert ours.status == "ok" and ours.trace_complete
    assert ours.trace.shape == (len(theirs), 6) and len(theirs) > 50
    np.testing.assert_array_equal(ours.trace[:, 5], theirs[:, 5])  # the order of every step
    assert ours.trace[0, 5] == 1 and ours.trace[:, 5].max() >= 4  # from order 1 up
    assert (ours.evaluations, ours.jacobians) == (solver.nfev, solver.njev)
    assert ours.trace[-1, 0] == T_FINAL and ours.t_reached == T_FINAL
    np.testing.assert_allclose(ours.trace[:, 0], theirs[:, 0], rtol=20 * EPS / tol, atol=0)
    state_bound = 100 * EPS / tol * (1.0 + np.abs(theirs[:, 1:5]))
    assert np.all(np.abs(ours.trace[:, 1:5] - theirs[:, 1:5]) <= state_bound)
    np.testing.assert_array_equal(ours.final, ours.trace[-1, 1:5])


@pytest.mark.parametrize("case", list(CASES))
def test_bdf_trace_samples_are_scipys_dense_output_and_end_each_step_on_the_step_itself(case):
    tol = 1e-6
    sampled, stepped = driver(case, tol, samples=SAMPLES), driver(case, tol)
    _, dense, _ = scipy_bdf(case, tol)
    rows = sampled.trace.reshape(-1, SAMPLES, 6)
    np.testing.assert_array_equal(rows[:, -1], stepped.trace)  # sampling does not change the steps
    assert sampled.accepted == stepped.accepted and sampled.evaluations == stepped.evaluations
    inner = rows[:, :-1].reshape(-1, 6)
    np.testing.assert_array_equal(inner[:, 5], np.repeat(stepped.trace[:, 5], SAMPLES - 1))  # the step's order
    np.testing.assert_allclose(inner[:, 0], dense[:, 0], rtol=20 * EPS / tol, atol=0)
    state_bound = 100 * EPS / tol * (1.0 + np.abs(dense[:, 1:5]))
    assert np.all(np.abs(inner[:, 1:5] - dense[:, 1:5]) <= state_bound)
    starts = np.concatenate([[0.0], stepped.trace[:-1, 0]])  # the samples lie inside their steps, in order
    assert np.all((starts[:, None] < rows[:, :, 0]) & (rows[:, :, 0] <= stepped.trace[:, None, 0]))


def test_bdf_outputs_are_scipys_dense_output_and_leave_the_steps_as_they_are():
    law, x0 = CASES["case1"]
    gains, plant, tol = law.vector(), PLANT.vector(), 1e-6
    t = np.linspace(0.0, T_FINAL, 301)
    theirs = solve_ivp(
        lambda _t, s: ref.closed_loop(s, gains, plant), (0.0, T_FINAL), x0, method="BDF", rtol=tol, atol=tol,
        jac=lambda _t, s: ref.closed_loop_jacobian(s, gains, plant), t_eval=t,
    ).y.T[1:]  # fmt: skip
    kwargs = {"compiler": find_compiler(), "method": "bdf", "rtol": tol, "atol": tol}
    ours = adaptive.integrate_adaptive(closed_loop_of(law), x0, gains, plant, t[1:], **kwargs)
    bare = adaptive.integrate_adaptive(closed_loop_of(law), x0, gains, plant, t[-1:], **kwargs)
    assert ours.accepted[0] == bare.accepted[0] == len(scipy_bdf("case1", tol)[0])
    np.testing.assert_array_equal(ours.states[0, -1], bare.states[0, -1])
    assert np.all(np.abs(ours.states[0] - theirs) <= 100 * EPS / tol * (1.0 + np.abs(theirs)))


def test_bdf_converges_to_dop853_as_the_tolerance_shrinks():
    # Case 1 to 5 s against SciPy's DOP853 at 1e-12.  BDF controls the local error of orders 1 to 5, and the
    # swing-up amplifies it: the global error is far above the tolerance (measured 5.8e-2, 9.4e-4, 1.1e-5).
    law, x0 = CASES["case1"]
    t = np.linspace(0.0, 5.0, 501)
    expected = solve_ivp(
        lambda _t, s: ref.closed_loop(s, law.vector(), PLANT.vector()), (0.0, 5.0), x0, method="DOP853",
        rtol=1e-12, atol=1e-12, t_eval=t,
    ).y.T[1:]  # fmt: skip
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        runs = adaptive.integrate_adaptive(
            closed_loop_of(law), x0, law.vector(), PLANT.vector(), t[1:], compiler=find_compiler(), method="bdf",
            rtol=tol, atol=tol,
        )  # fmt: skip
        assert runs.status[0] == "ok"
        errors.append(np.abs(runs.states[0] - expected).max())
    assert errors[0] > 20 * errors[1] > 400 * errors[2] and errors[2] < 1e-4, errors


def test_bdf_stops_on_the_track_edge_where_scipy_sees_the_cart_leave_it():
    law, x0 = CASES["case1"]
    x_max = 0.5

    def edge(_t, s):
        return s[0] ** 2 - x_max**2

    edge.terminal = True
    expected = solve_ivp(
        lambda _t, s: ref.closed_loop(s, law.vector(), PLANT.vector()), (0.0, 3.0), x0, method="DOP853",
        rtol=1e-12, atol=1e-12, events=edge,
    )  # fmt: skip
    (t_event,) = expected.t_events[0]
    runs = adaptive._run_one(
        closed_loop_of(law), find_compiler(), "bdf", np.array(x0), law.vector(), PLANT.vector(),
        np.linspace(0.01, 3.0, 300), 1e-10, 1e-10, 100_000, x_max=x_max, trace_capacity=100_000, trace_samples=3,
    )  # fmt: skip
    assert runs.status == "off-track" and abs(runs.t_reached - t_event) < 1e-7
    np.testing.assert_allclose(runs.final, expected.y_events[0][0], rtol=0, atol=1e-7)
    assert abs(abs(runs.final[0]) - x_max) < 1e-12
    # the last traced step ends at the event, its samples a third and two thirds of the way there
    assert runs.trace.shape == (3 * runs.accepted, 6) and runs.trace_complete
    np.testing.assert_array_equal(runs.trace[-1, :5], [runs.t_reached, *runs.final])
    t_start = runs.trace[-4, 0]
    np.testing.assert_allclose(np.diff(runs.trace[-4:, 0]), (runs.t_reached - t_start) / 3, rtol=1e-9)
    assert np.isnan(runs.states[np.linspace(0.01, 3.0, 300) > t_event]).all()


def test_bdf_gives_up_on_a_sliding_mode_where_scipys_bdf_does():
    # u = -20 N sign(xdot + x): the state reaches xdot = -x and chatters on it (a Filippov sliding mode), where no
    # Newton iteration converges; ours gives up, with steps below 10 units in the last place of t, where SciPy's
    # steps collapse too.
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    law = ca.Function("sliding", [state, gains, params], [ca.if_else(state[2] + state[0] > 0, -gains[0], gains[0])])
    controller = pendulum.CasadiController(law, [20.0], gain_names=("F",))
    x0 = np.array([[0.01, math.pi, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0]])

    def rhs(_t, s):
        u = -20.0 if s[2] + s[0] > 0 else 20.0
        return ref.open_loop(s[None], np.array([u]), PLANT.vector()[None])[0]

    runs = adaptive.integrate_adaptive(
        closed_loop_of(controller), x0, [20.0], PLANT.vector(), np.linspace(1.0, 10.0, 10), compiler=find_compiler(),
        method="bdf", max_steps=5000,
    )  # fmt: skip
    assert runs.status.tolist() == ["step_too_small", "step_too_small"]
    for i in range(2):
        stalled = scipy_bdf_stall(rhs, x0[i])
        assert runs.t_reached[i] == pytest.approx(stalled, rel=1e-6)


def scipy_bdf_stall(rhs, x0) -> float:
    """Where SciPy's BDF stalls: the time at which it gives up ("step size is less than spacing"), or where its
    step first collapses below 1000 units in the last place of t.  SciPy 1.17 no longer gives up on the
    sliding mode from hanging: it creeps on with steps of 1e-16 to 1e-14 s (2.6 million evaluations and 11
    minutes to give up at 6.24808e-4 s), having stalled at 6.2480484e-4 s within its first 100 steps."""
    from scipy.integrate import BDF

    solver = BDF(rhs, 0.0, x0, 10.0, rtol=1e-8, atol=1e-8)
    for _ in range(1000):
        solver.step()
        if solver.status == "failed":
            assert "step size is less than spacing" in solver.message
            return solver.t
        if solver.step_size is not None and solver.step_size < 1000 * np.spacing(solver.t):
            return solver.t
    raise AssertionError(f"SciPy's BDF neither gave up nor stalled in 1000 steps (at t = {solver.t})")


def test_bdf_batches_equal_single_runs_whatever_the_threads():
    law = pendulum.Unified()
    rng = np.random.default_rng(7)
    x0 = np.column_stack([rng.uniform(-0.5, 0.5, 9), rng.uniform(-math.pi, math.pi, 9), np.zeros((9, 2))])
    t = np.linspace(0.5, 5.0, 10)
    kwargs = {"compiler": find_compiler(), "method": "bdf", "rtol": 1e-7, "atol": 1e-7, "runaway": 100.0}
    loop, gains, plant = closed_loop_of(law), law.vector(), PLANT.vector()
    one = adaptive.integrate_adaptive(loop, x0, gains, plant, t, threads=1, **kwargs)
    two = adaptive.integrate_adaptive(loop, x0, gains, plant, t, threads=2, **kwargs)
    np.testing.assert_array_equal(one.states, two.states)
    for i in (0, 4, 8):
        single = adaptive.integrate_adaptive(loop, x0[i], gains, plant, t, **kwargs)
        np.testing.assert_array_equal(single.states[0], one.states[i])
        assert (single.status[0], single.accepted[0], single.jacobians[0]) == (
            one.status[i],
            one.accepted[i],
            one.jacobians[i],
        )
