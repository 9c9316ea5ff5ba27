"""The adaptive DOPRI5 and DOP853 integrators in compiled C, each checked against SciPy or the OS.

(Method "bdf" is checked step by step against SciPy's BDF in tests/test_bdf.py; here it shares the tests of
runs that stop early and of batches.)

References: SciPy's DOP853 at rtol = atol = 1e-12 on the hand-written model of tests/reference_model.py
(the printed eqs. (1)-(2)), SciPy's own RK45/DOP853 steps and dense outputs, SciPy event location for
kinks and runaways, and the resident memory the operating system reports.  Nothing is compared with
an earlier output of this code.
"""

import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import DOP853, RK45, solve_ivp
from scipy.signal import place_poles

import pendulum
from pendulum.model import closed_loop_of
from pendulum.simulation import _adaptive as adaptive
from pendulum.simulation import find_compiler
from tests import reference_model as ref
from tests.peak_memory import VM_HWM_SOURCE

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("dopri5", "dop853")
STOPPING_METHODS = (*METHODS, "bdf")  # the tests of runs that stop early and of threaded batches
DRIVER = ROOT / "pendulum" / "simulation"
PARTS = re.findall(r'^#include "(adaptive_\w+\.c)"$', (DRIVER / "adaptive.c").read_text(), re.MULTILINE)
SCIPY_METHOD = {"dopri5": RK45, "dop853": DOP853}
PLANT = pendulum.Params()

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="the adaptive methods need a C compiler")


def reference(x0, t, gains, plant=PLANT, events=None):
    """SciPy DOP853 at 1e-12 on the reference model under law (9)."""
    g, p = np.asarray(gains, dtype=float), plant.vector()
    return solve_ivp(
        lambda _t, s: ref.closed_loop(s, g, p), (0.0, t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-12,
        t_eval=t, events=events,
    )  # fmt: skip


@pytest.fixture(scope="module")
def paper_references():
    """Cases 1 and 2 over 20 s on 2001 output times, by SciPy."""
    t = np.linspace(0.0, 20.0, 2001)
    out = {}
    for number in (1, 2):
        case = pendulum.paper_case(number)
        solution = reference(case.initial_state(), t, case.controller.vector(), case.params)
        assert solution.success
        out[number] = solution.y.T
    return t, out


def traced_run(loop, method, x0, gains, t_out, tol, beta=None, samples=1, x_max=math.inf, capacity=200_000):
    """One run through the driver with its accepted steps recorded, ``samples`` rows each (and, optionally,
    another PI beta)."""
    library = adaptive._library(loop, find_compiler())
    return adaptive._run(
        library, method, 1, np.atleast_2d(np.asarray(x0, dtype=float)), np.atleast_2d(gains),
        PLANT.vector()[None, :], np.zeros(1), np.asarray(t_out, dtype=float), tol, tol, 10**6, math.inf,
        library.beta[method] if beta is None else beta, 1, 1, trace_capacity=capacity, x_max=x_max,
        trace_samples=samples,
    )  # fmt: skip


def one_step(loop, method, y, gains, h, tol, theta):
    """One step of size h by the driver: y_new, the error norm, and the dense output at theta."""
    library = adaptive._library(loop, find_compiler())
    y, gains, params = (np.ascontiguousarray(v, dtype=float) for v in (y, gains, PLANT.vector()))
    theta = np.ascontiguousarray(theta, dtype=float)
    y_new, err, dense = np.empty(4), np.empty(1), np.empty((theta.size, 4))
    code = library.step(
        adaptive.ADAPTIVE_METHODS.index(method), y.ctypes.data, gains.ctypes.data, params.ctypes.data, h, tol, tol,
        theta.ctypes.data, theta.size, y_new.ctypes.data, err.ctypes.data, dense.ctypes.data,
    )  # fmt: skip
    assert code == 0
    return y_new, float(err[0]), dense


# --- accuracy against SciPy's DOP853 at 1e-12 -------------------------------------------------------------


@pytest.mark.parametrize("number", [1, 2], ids=["case1", "case2"])
@pytest.mark.parametrize("method", METHODS)
def test_paper_cases_converge_to_dop853_as_the_tolerance_shrinks_and_reach_1e6_in_every_state(
    method, number, paper_references
):
    t, expected = paper_references
    case = pendulum.paper_case(number)
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        traj = pendulum.simulate(
            case.x0, 20.0, params=case.params, controller=case.controller, method=method, rtol=tol, atol=tol
        )
        np.testing.assert_array_equal(traj.t, t)
        errors.append(np.abs(traj.states - expected[number]).max(axis=0))
    worst = [e.max() for e in errors]
    assert worst[0] > 10 * worst[1] > 100 * worst[2], f"max error at rtol = atol = 1e-6, 1e-8, 1e-10: {worst}"
    assert errors[-1].max() < 1e-6, f"max error per state at 1e-10: {errors[-1]}"


# --- the method, step by step, against SciPy's implementation ---------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_one_step_its_error_norm_and_its_dense_output_equal_scipys_for_the_same_step(method):
    # From a state in the swing-up of case 1, one step of the size the integrator takes there.
    loop, gains = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector()
    y0 = reference([0.01, math.pi, 0.0, 0.0], np.array([0.0, 0.9]), gains).y[:, -1]
    h, tol = 1e-2, 1e-7 if method == "dopri5" else 1e-10  # an error norm of 0.14, 0.27
    theta = np.linspace(0.0, 1.0, 9)
    y_new, err, dense = one_step(loop, method, y0, gains, h, tol, theta)

    solver = SCIPY_METHOD[method](
        lambda _t, s: ref.closed_loop(s, gains, PLANT.vector()), 0.0, y0, 2 * h, first_step=h, rtol=tol, atol=tol
    )
    solver.step()
    assert solver.t == h  # SciPy accepted the same step
    scale = tol + np.maximum(np.abs(y0), np.abs(solver.y)) * tol
    np.testing.assert_allclose(y_new, solver.y, rtol=1e-13, atol=1e-13)
    assert err == pytest.approx(solver._estimate_error_norm(solver.K, h, scale), rel=1e-6)
    assert 0.01 < err < 1.0  # a step that the error test looks at, and accepts
    np.testing.assert_allclose(dense, solver.dense_output()(theta * h).T, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("method", METHODS)
def test_dense_output_at_the_step_times_equals_the_step_values(method):
    loop, gains = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector()
    run = traced_run(loop, method, [0.01, math.pi, 0.0, 0.0], gains, [2.0], 1e-8)
    t_steps = np.concatenate([[0.0], run.trace[:, 0]])
    y_steps = np.vstack([[0.01, math.pi, 0.0, 0.0], run.trace[:, 1:5]])
    assert t_steps[-1] == 2.0 and len(t_steps) > 50
    for k in range(len(t_steps) - 1):
        y_new, _, dense = one_step(loop, method, y_steps[k], gains, t_steps[k + 1] - t_steps[k], 1e-8, [0.0, 1.0])
        np.testing.assert_array_equal(y_new, y_steps[k + 1])  # the step itself, recomputed
        np.testing.assert_array_equal(dense[0], y_steps[k])
        np.testing.assert_allclose(dense[1], y_steps[k + 1], rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_output_times_are_interpolated_and_do_not_change_the_steps(method):
    loop, gains = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector()
    x0 = [0.01, math.pi, 0.0, 0.0]
    bare = traced_run(loop, method, x0, gains, [5.0], 1e-9)
    dense = traced_run(loop, method, x0, gains, np.linspace(0.0, 5.0, 2001)[1:], 1e-9)
    np.testing.assert_array_equal(dense.trace, bare.trace)
    assert dense.states[0, -1].tolist() == bare.states[0, -1].tolist()
    # between the steps, the outputs are as accurate as the steps themselves
    expected = reference(x0, np.linspace(0.0, 5.0, 2001), gains).y.T[1:]
    at_steps = reference(x0, np.concatenate([[0.0], bare.trace[:, 0]]), gains).y.T[1:]
    step_error = np.abs(bare.trace[:, 1:5] - at_steps).max()
    assert np.abs(dense.states[0] - expected).max() < 3 * step_error


@pytest.mark.parametrize(("method", "scipy_method"), [("dopri5", "RK45"), ("dop853", "DOP853")])
def test_with_scipys_controller_the_steps_are_scipys(method, scipy_method):
    # beta = 0 is SciPy's step-size controller; initial step, error norm and step rule are then SciPy's.
    case = pendulum.paper_case(2)
    loop, gains = closed_loop_of(case.controller), case.controller.vector()
    for tol in (1e-6, 1e-8):
        ours = traced_run(loop, method, case.x0, gains, [5.0], tol, beta=0.0)
        theirs = solve_ivp(
            lambda _t, s: ref.closed_loop(s, gains, PLANT.vector()), (0.0, 5.0), case.x0, method=scipy_method,
            rtol=tol, atol=tol,
        )  # fmt: skip
        assert len(ours.trace) == len(theirs.t) - 1
        assert ours.evaluations[0] == theirs.nfev
        np.testing.assert_allclose(ours.trace[:, 0], theirs.t[1:], rtol=0, atol=1e-4)


# --- laws with kinks and switches -------------------------------------------------------------------------


def saturated_feedback(u_max: float) -> tuple[pendulum.CasadiController, np.ndarray]:
    """u = -K (x - [0.5, 0, 0, 0]) clipped to |u| <= u_max with if_else; K places the poles -2..-5."""
    A, B = pendulum.open_loop_linearization("up", params=PLANT)
    K = place_poles(A, B, [-2.0, -3.0, -4.0, -5.0]).gain_matrix[0]
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 5), ca.SX.sym("params", 6)
    u = -ca.dot(gains[:4], state - ca.vertcat(gains[4], 0, 0, 0))
    u = ca.if_else(u > u_max, u_max, ca.if_else(u < -u_max, -u_max, u))
    law = ca.Function("saturated_feedback", [state, gains, params], [u])
    return pendulum.CasadiController(law, np.append(K, 0.5), gain_names=("Kx", "Kth", "Kxd", "Kthd", "x_ref")), K


def piecewise_reference(force, x0, t, events):
    """DOP853 at 1e-12 on the reference model under ``force(state)``, restarted just past every switch or
    kink that ``events`` locate, so that no SciPy step straddles one.  Returns the states and the kinks."""

    def rhs(_t, s):
        return ref.open_loop(s[None], np.array([force(s)]), PLANT.vector()[None])[0]

    for event in events:
        event.terminal = True
    pieces, start, state, kinks = [], 0.0, np.asarray(x0, dtype=float), []
    while True:
        solution = solve_ivp(
            rhs, (start, t[-1]), state, method="DOP853", rtol=1e-12, atol=1e-12, events=events, dense_output=True
        )
        assert solution.success
        if solution.status == 0:
            pieces.append(solution.sol(t[t >= start]).T)
            return np.concatenate(pieces), np.array(kinks)
        stop = min(np.concatenate(solution.t_events))
        kinks.append(stop)
        pieces.append(solution.sol(t[(t >= start) & (t < stop)]).T)
        start, state = stop + 1e-12, solution.sol(stop + 1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_a_saturated_if_else_law_integrates_like_scipy_with_the_kinks_located(method):
    controller, K = saturated_feedback(u_max=10.0)
    x0, t = np.array([0.0, 0.3, 0.0, 0.0]), np.linspace(0.0, 3.0, 31)

    def linear(s):
        return -K @ (s - [0.5, 0.0, 0.0, 0.0])

    expected, kinks = piecewise_reference(
        lambda s: np.clip(linear(s), -10.0, 10.0),
        x0,
        t,
        [lambda _t, s: linear(s) - 10.0, lambda _t, s: linear(s) + 10.0],
    )
    assert len(kinks) >= 1 and abs(linear(x0)) > 10.0  # starts saturated, and leaves it
    traj = pendulum.simulate(x0, 3.0, controller=controller, method=method, rtol=1e-10, atol=1e-10, n_points=31)
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-7)
    assert np.abs(traj.u).max() == pytest.approx(10.0)
    # the steps shrink at the kink, and the run goes on past it
    run = traced_run(closed_loop_of(controller), method, x0, controller.vector(), [3.0], 1e-10)
    times = np.concatenate([[0.0], run.trace[:, 0]])
    steps = np.diff(times)
    for kink in kinks:
        assert steps[np.searchsorted(times, kink) - 1] < steps.max() / 100


@pytest.mark.parametrize("method", METHODS)
def test_a_bang_bang_law_integrates_through_its_switches_like_scipy(method):
    # u = -2 N sign(x): the cart oscillates about x = 0 under the hanging pendulum, crossing the switch
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    law = ca.Function("bang_bang", [state, gains, params], [ca.if_else(state[0] > 0, -gains[0], gains[0])])
    controller = pendulum.CasadiController(law, [2.0], gain_names=("F",))
    x0, t = np.array([0.3, math.pi, 0.0, 0.0]), np.linspace(0.0, 3.0, 31)
    expected, switches = piecewise_reference(lambda s: -2.0 * np.sign(s[0]), x0, t, [lambda _t, s: s[0]])
    assert len(switches) >= 2
    traj = pendulum.simulate(x0, 3.0, controller=controller, method=method, rtol=1e-11, atol=1e-11, n_points=31)
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-7)


# --- runs that stop early ---------------------------------------------------------------------------------


@pytest.mark.parametrize("method", STOPPING_METHODS)
def test_a_runaway_run_is_stopped_where_scipy_sees_it_run_away_and_flagged_diverged(method):
    # theta0 = -2.414 lies in one of the narrow bands where the cart runs away (the sweep of tests/test_batch.py)
    x0 = [[0.01, math.pi, 0, 0], [0.01, -2.414, 0, 0]]
    result = pendulum.simulate_batch(x0, 10.0, method=method, rtol=1e-9, atol=1e-9, n_points=101)
    assert result.status.tolist() == ["converged", "diverged"]

    def runaway(_t, s):
        return 100.0 - max(abs(s[0]), abs(s[2]))

    runaway.terminal = True
    seen = reference(np.array(x0[1], dtype=float), np.array([0.0, 10.0]), pendulum.Unified().vector(), events=runaway)
    (t_event,) = seen.t_events[0]
    t_reached = result.info["t_reached"]
    assert t_reached[0] == 10.0 and t_event <= t_reached[1] < t_event + 0.05
    # the final state is where it stopped, at the bound; the outputs after it are NaN
    assert max(abs(result.final[1, 0]), abs(result.final[1, 2])) >= 100.0
    assert np.isnan(result.states[1][result.t > t_reached[1]]).all()
    assert np.isfinite(result.states[1][result.t < t_event]).all()
    single = pendulum.simulate(x0[1], 10.0, method=method, rtol=1e-9, atol=1e-9, n_points=101)
    assert single.status == "diverged" and single.t[-1] == t_reached[1] and single.message.startswith("diverged: ")


@pytest.mark.parametrize("method", STOPPING_METHODS)
def test_a_law_that_turns_nan_stops_the_run_where_it_does_and_flags_it_non_finite(method):
    # u = 5 sqrt(1 - x): the cart is pushed right and coasts past x = 1, where the law is NaN
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    law = ca.Function("root_law", [state, gains, params], [gains[0] * ca.sqrt(1 - state[0])])
    controller = pendulum.CasadiController(law, [5.0], gain_names=("k",))
    result = pendulum.simulate_batch([0.0, 0.0, 0.0, 0.0], 5.0, controller=controller, method=method)
    assert result.status.tolist() == ["non-finite"]

    def rhs(_t, s):
        return ref.open_loop(s[None], np.array([5.0 * math.sqrt(max(1 - s[0], 0.0))]), PLANT.vector()[None])[0]

    past_one = lambda _t, s: s[0] - 1.0  # noqa: E731
    past_one.terminal = True
    seen = solve_ivp(rhs, (0.0, 5.0), np.zeros(4), method="DOP853", rtol=1e-12, atol=1e-12, events=past_one)
    assert result.info["t_reached"][0] == pytest.approx(seen.t_events[0][0], abs=1e-3)
    single = pendulum.simulate([0.0, 0.0, 0.0, 0.0], 5.0, controller=controller, method=method)
    assert single.status == "non-finite" and single.message.startswith("non-finite: ")
    assert single.info["t_reached"] == pytest.approx(seen.t_events[0][0], abs=1e-3)


@pytest.mark.parametrize("method", STOPPING_METHODS)
def test_a_finite_time_blow_up_ends_the_run_naming_the_time_reached(method):
    # c < 0 turns the coupled dissipation into a cubic positive feedback (as in tests/test_simulate.py)
    traj = pendulum.simulate([0.01, math.pi, 0, 0], 20.0, controller=pendulum.Unified(c=-100.0), method=method)
    assert traj.status in ("diverged", "non-finite", "failed") and 0.0 < traj.info["t_reached"] < 1.0
    assert f"at t = {traj.info['t_reached']:.6g} s of 20 s" in traj.message, traj.message


def sliding_mode() -> pendulum.CasadiController:
    """u = -20 N sign(xdot + x): the state reaches xdot = -x and chatters on it (a Filippov sliding mode)."""
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    u = ca.if_else(state[2] + state[0] > 0, -gains[0], gains[0])
    return pendulum.CasadiController(ca.Function("sliding", [state, gains, params], [u]), [20.0], gain_names=("F",))


# (BDF gives up on the sliding mode long before 5000 steps, where SciPy's BDF does: see tests/test_bdf.py)
@pytest.mark.parametrize(
    ("method", "controller", "max_steps"),
    [*((method, pendulum.Unified(), 50) for method in STOPPING_METHODS),
     *((method, sliding_mode(), 5000) for method in METHODS)],
    ids=[*(f"paper-law-{method}" for method in STOPPING_METHODS), *(f"sliding-mode-{method}" for method in METHODS)],
)  # fmt: skip
def test_exhausting_max_steps_is_a_failed_run_not_a_hang(method, controller, max_steps):
    x0 = [[0.01, math.pi, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0]]
    result = pendulum.simulate_batch(x0, 10.0, controller=controller, method=method, max_steps=max_steps, n_points=11)
    assert result.status.tolist() == ["failed", "failed"]
    np.testing.assert_array_equal(result.info["nsteps"] + result.info["netfails"], [max_steps, max_steps])
    assert (result.info["t_reached"] < 10.0).all() and np.isfinite(result.final).all()  # where each gave up
    single = pendulum.simulate(x0[0], 10.0, controller=controller, method=method, max_steps=max_steps)
    assert single.status == "failed" and f"used its max_steps = {max_steps} steps" in single.message
    assert single.message == result.message(0)


# --- batches ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_batch_runs_equal_single_runs_run_by_run(method, rng):
    x0 = ref.random_states(rng, 6) * [0.3, 1.0, 0.3, 0.3]
    gains = np.tile(pendulum.Unified().vector(), (6, 1)) * rng.uniform(0.8, 1.2, (6, 6))
    plants = np.tile(PLANT.vector(), (6, 1)) * rng.uniform(0.8, 1.2, (6, 6))
    batch = pendulum.simulate_batch(x0, 3.0, gains=gains, plants=plants, method=method, rtol=1e-9, atol=1e-9,
                                    n_points=31)  # fmt: skip
    assert batch.method == method and np.isnan(batch.dt)
    for i in range(6):
        single = pendulum.simulate(
            x0[i], 3.0, params=pendulum.Params(*plants[i]), controller=pendulum.Unified(*gains[i]), method=method,
            rtol=1e-9, atol=1e-9, n_points=31,
        )  # fmt: skip
        np.testing.assert_array_equal(batch.states[i], single.states)
        counts = ("nsteps", "nfevals", "netfails", "njevals", "t_reached")
        assert batch.trajectory(i).info == {key: single.info[key] for key in counts if key in single.info}
        assert batch.trajectory(i).method == method


@pytest.mark.skipif(not adaptive.openmp_available(find_compiler() or "cc"), reason="needs OpenMP for threads")
@pytest.mark.parametrize("method", STOPPING_METHODS)
def test_serial_and_threaded_batches_are_identical(method):
    theta = np.linspace(-math.pi, math.pi, 97)  # several chunks of runs per thread
    theta[[10, 50]] = -2.414, 2.414  # and two that run away (the sweep of tests/test_batch.py)
    x0 = np.column_stack([np.full(97, 0.01), theta, np.zeros(97), np.zeros(97)])
    runs = [pendulum.simulate_batch(x0, 6.0, method=method, threads=n, n_points=7) for n in (1, 2, 3)]
    for other in runs[1:]:
        np.testing.assert_array_equal(other.states, runs[0].states)
        np.testing.assert_array_equal(other.status, runs[0].status)
        for key in ("nsteps", "netfails", "nfevals", "t_reached"):
            np.testing.assert_array_equal(other.info[key], runs[0].info[key])
    assert 0 < runs[0].counts()["diverged"] < 97


MEMORY_PROBE = (
    VM_HWM_SOURCE
    + """
import sys
import numpy as np
import pendulum
def peak_mb():
    return vm_hwm() / 2**20
for method in ("dopri5", "dop853"):  # load and run once: the library, numpy and casadi are in memory
    pendulum.simulate([0.01, np.pi, 0, 0], 1.0, method=method, n_points=2)
before = peak_mb()
for method in ("dopri5", "dop853"):
    traj = pendulum.simulate([0.01, np.pi, 0, 0], 1000.0, method=method, n_points=2, rtol=1e-10, atol=1e-10)
    assert traj.info["nsteps"] > 10000, traj.info
print(peak_mb() - before)
"""
)


def test_a_1000_s_run_with_two_outputs_keeps_memory_bounded():
    child = subprocess.run([sys.executable, "-c", MEMORY_PROBE], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert child.returncode == 0, child.stderr
    growth_mb = float(child.stdout.split()[-1])
    assert growth_mb < 200, f"peak resident memory grew by {growth_mb:.1f} MB"


# --- interface --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "kwargs", "message"),
    [
        (pendulum.simulate, dict(method="dopri5", dt=1e-3), "dt applies to fixed-step method='rk4' only"),
        (pendulum.simulate, dict(method="dop853", rtol=0.0), "rtol must be positive"),
        (pendulum.simulate, dict(method="dopri5", rtol=1e-16), "100 machine epsilons"),
        (pendulum.simulate, dict(method="dop853", max_steps=0), "max_steps must be a positive integer"),
        (pendulum.simulate, dict(method="rk4", rtol=1e-9), "rtol applies to the adaptive methods only"),
        (pendulum.simulate_batch, dict(method="dopri5", dt=1e-3), "dt applies to fixed-step method='rk4' only"),
        (pendulum.simulate_batch, dict(method="rk4", rtol=1e-9), "rtol applies to the adaptive methods"),
        (pendulum.simulate_batch, dict(method="rk4-numpy", max_steps=10), "max_steps applies to the adaptive methods"),
        (pendulum.simulate_batch, dict(method="dop853", max_steps=1.5), "max_steps must be a positive integer"),
        (pendulum.simulate_batch, dict(method="dopri5", atol=-1.0), "atol must be positive"),
    ],
)
def test_bad_options_raise_value_error_naming_the_problem(call, kwargs, message):
    with pytest.raises(ValueError, match=message) as caught:
        call([0.01, math.pi, 0.0, 0.0], 1.0, **kwargs)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("call", [pendulum.simulate, pendulum.simulate_batch])
def test_without_a_compiler_the_adaptive_methods_raise_a_one_line_compiler_error(call, monkeypatch):
    monkeypatch.setattr(adaptive, "find_compiler", lambda: None)
    with pytest.raises(pendulum.simulation.CompilerError, match="needs a C compiler") as caught:
        call([0.01, math.pi, 0.0, 0.0], 1.0, method="dopri5")
    assert "\n" not in str(caught.value) and "method='cvodes'" in str(caught.value)


def test_the_driver_and_all_its_parts_ship_in_the_wheel(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--wheel-dir", str(tmp_path),
         str(ROOT)], check=True, capture_output=True, timeout=300,
    )  # fmt: skip
    (wheel,) = tmp_path.glob("pendulum_swingup-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        for name in ("adaptive.c", *PARTS):
            assert archive.read(f"pendulum/simulation/{name}").decode() == (DRIVER / name).read_text(), name


def test_every_part_of_the_driver_is_in_the_translation_unit_and_so_in_the_hash_that_names_the_library(
    tmp_path, monkeypatch
):
    assert len(PARTS) >= 5 and sorted(PARTS) == sorted(path.name for path in DRIVER.glob("adaptive_*.c"))
    source = adaptive.adaptive_source(closed_loop_of(pendulum.Unified()))
    for name in PARTS:
        assert (DRIVER / name).read_text().rstrip("\n") in source, name
    assert not re.search(r'^#include "adaptive_', source, re.MULTILINE)
    # a change in any part changes the driver's text (read afresh for every law)
    for name in ("adaptive.c", *PARTS):
        (tmp_path / name).write_text((DRIVER / name).read_text())
    monkeypatch.setattr(adaptive, "resources", SimpleNamespace(files=lambda _package: tmp_path))
    assert adaptive._driver() in source
    (tmp_path / PARTS[-1]).write_text((DRIVER / PARTS[-1]).read_text() + "/* changed */\n")
    assert adaptive._driver() not in source and "/* changed */" in adaptive._driver()


def test_the_c_codes_of_methods_and_statuses_are_generated_from_the_python_tuples():
    source = adaptive.adaptive_source(closed_loop_of(pendulum.Unified()))
    driver = source[source.index('#line 1 "adaptive.c"') :]
    for prefix, names in (("METHOD", adaptive.ADAPTIVE_METHODS), ("STATUS", adaptive.RUN_STATUSES)):
        defined = re.findall(rf"^\s*({prefix}_\w+) = (\d+),$", source, re.MULTILINE)
        symbols = [prefix + "_" + re.sub(r"\W", "_", name).upper() for name in names]  # "non-finite": NON_FINITE
        assert defined == [(symbol, str(code)) for code, symbol in enumerate(symbols)]
        assert not re.search(rf"{prefix}_\w+ =", driver)  # no hand-written copy in the driver
    assert "STATUS_NON_FINITE" in driver and "METHOD_BDF" in driver  # which uses them by name


# --- the trace of the accepted steps ----------------------------------------------------------------------


@pytest.mark.parametrize(("method", "scipy_method"), [("dopri5", RK45), ("dop853", DOP853)])
def test_trace_samples_are_scipys_dense_output_of_each_step_and_end_on_the_step_itself(method, scipy_method):
    loop, gains, x0 = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector(), [0.01, math.pi, 0.0, 0.0]
    sampled = traced_run(loop, method, x0, gains, [2.0], 1e-8, samples=4)
    stepped = traced_run(loop, method, x0, gains, [2.0], 1e-8)
    rows = sampled.trace.reshape(-1, 4, 6)
    np.testing.assert_array_equal(rows[:, -1], stepped.trace)  # the same steps, each ending on its own end
    assert sampled.trace_complete and stepped.trace_complete and (sampled.trace[:, 5] == 0).all()
    starts = np.vstack([[0.0, *x0], stepped.trace[:-1, :5]])
    theta = np.arange(1, 4) / 4
    for k in range(0, len(starts), 20):  # SciPy's step from the same state, of the same size (loose tolerances:
        t, t_new = starts[k, 0], stepped.trace[k, 0]  # it accepts it), and its dense output
        solver = scipy_method(
            lambda _t, s: ref.closed_loop(s, gains, PLANT.vector()), t, starts[k, 1:], t_new, first_step=t_new - t,
            rtol=1e-2, atol=1e-2,
        )  # fmt: skip
        solver.step()
        assert solver.t == t_new
        np.testing.assert_array_equal(rows[k, :-1, 0], t + theta * (t_new - t))
        np.testing.assert_allclose(rows[k, :-1, 1:5], solver.dense_output()(rows[k, :-1, 0]).T, rtol=1e-12, atol=1e-12)


def test_auto_traces_its_dop853_steps_as_order_0_and_its_bdf_steps_with_their_orders():
    law = pendulum.Unified(k1=2.0, k2=1400.0, k3=6.0, k4=600.0, c=3.0)  # stiff: switches after about 40 steps
    sampled = traced_run(closed_loop_of(law), "auto", [0.1, 0.3, 0.0, 0.0], law.vector(), [3.0], 1e-8, samples=2)
    stepped = traced_run(closed_loop_of(law), "auto", [0.1, 0.3, 0.0, 0.0], law.vector(), [3.0], 1e-8)
    np.testing.assert_array_equal(sampled.trace[1::2], stepped.trace)
    orders = stepped.trace[:, 5]
    switch = int(np.argmax(orders > 0))
    assert 20 < switch < 100 and (orders[:switch] == 0).all() and set(orders[switch:]) <= {1, 2, 3, 4, 5}
    assert orders[switch] == 5  # a BDF stretch starts at order 5 from DOP853's history
    np.testing.assert_array_equal(sampled.trace[0::2, 5], orders)


@pytest.mark.parametrize("method", adaptive.ADAPTIVE_METHODS)
def test_a_traced_run_that_leaves_the_track_ends_its_last_step_at_the_event(method):
    loop, gains, x0 = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector(), [0.01, math.pi, 0.0, 0.0]
    run = traced_run(loop, method, x0, gains, [3.0], 1e-10, samples=3, x_max=0.5)
    assert run.status[0] == "off-track" and run.trace.shape == (3 * run.accepted[0], 6)
    np.testing.assert_array_equal(run.trace[-1, :5], [run.t_reached[0], *run.final[0]])
    t_start = run.trace[-4, 0]  # the end of the step before: the last step's samples are thirds of the way there
    np.testing.assert_allclose(np.diff(run.trace[-4:, 0]), (run.t_reached[0] - t_start) / 3, rtol=1e-9)
    assert np.all(np.abs(run.trace[:-1, 1]) < 0.5)


def test_a_trace_beyond_its_capacity_holds_its_first_rows_and_says_it_is_incomplete():
    loop, gains, x0 = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector(), [0.01, math.pi, 0.0, 0.0]
    full = traced_run(loop, "dopri5", x0, gains, [1.0], 1e-8, samples=2)
    cut = traced_run(loop, "dopri5", x0, gains, [1.0], 1e-8, samples=2, capacity=11)
    assert full.trace_complete and not cut.trace_complete
    np.testing.assert_array_equal(cut.trace, full.trace[:11])
    np.testing.assert_array_equal(cut.states, full.states)
    with pytest.raises(ValueError, match="trace_samples must be an integer of at least 1"):
        adaptive._run_one(
            loop, find_compiler(), "dopri5", np.array(x0), gains, PLANT.vector(), np.array([1.0]), 1e-8, 1e-8, 1000,
            trace_capacity=10, trace_samples=0,
        )  # fmt: skip


# --- method "auto": DOP853 that switches to BDF where the problem is stiff ------------------------------------


def test_auto_is_dop853_exactly_until_the_run_turns_stiff():
    # Over the first second of case 1 the swing-up is not stiff: no BDF step, the very same DOP853 steps.
    loop, gains, x0 = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector(), [0.01, math.pi, 0.0, 0.0]
    t = np.linspace(0.01, 1.0, 100)
    auto = adaptive.integrate_adaptive(loop, x0, gains, PLANT.vector(), t, compiler=find_compiler(), method="auto")
    dop = adaptive.integrate_adaptive(loop, x0, gains, PLANT.vector(), t, compiler=find_compiler(), method="dop853")
    assert auto.jacobians[0] == 0 and dop.jacobians[0] == 0
    np.testing.assert_array_equal(auto.states, dop.states)


@pytest.mark.parametrize("number", [1, 2])
@pytest.mark.parametrize("tol", [1e-8, 1e-10])
def test_auto_switches_once_the_pendulum_is_up_and_matches_scipy(paper_references, number, tol):
    t, references = paper_references
    case = pendulum.paper_case(number)
    loop = closed_loop_of(case.controller)
    runs = {
        method: adaptive.integrate_adaptive(
            loop,
            case.initial_state(),
            case.controller.vector(),
            case.params.vector(),
            t[1:],
            compiler=find_compiler(),
            method=method,
            rtol=tol,
            atol=tol,
        )
        for method in ("auto", "dop853")
    }
    auto, dop = runs["auto"], runs["dop853"]
    # the upright mode of -113 1/s: BDF takes over and needs far fewer evaluations than DOP853 alone, with a
    # Jacobian evaluated once or a few times per stretch, not once per step
    assert 1 <= auto.jacobians[0] <= 10 and auto.evaluations[0] < 0.6 * dop.evaluations[0]
    error = np.abs(auto.states[0] - references[number][1:]).max()
    # no worse than DOP853 itself at the same tolerance (its error comes from the swing-up, which both share)
    assert error <= 1.5 * np.abs(dop.states[0] - references[number][1:]).max() + 10 * tol


def test_auto_locates_a_track_edge_reached_during_bdf_steps():
    # Case 1's cart reaches its largest |x|, 2.083 m, at t = 5.07 s, well after the switch to BDF.
    x0, x_max = [0.01, math.pi, 0.0, 0.0], 2.05
    gains = pendulum.Unified().vector()

    def edge(_t, s):
        return s[0] ** 2 - x_max**2

    edge.terminal = True
    expected = reference(x0, np.linspace(0.0, 8.0, 801), gains, events=edge)
    t_event = float(expected.t_events[0][0])
    assert 4.0 < t_event < 5.07
    loop = closed_loop_of(pendulum.Unified())
    runs = adaptive.integrate_adaptive(
        loop, x0, gains, PLANT.vector(), np.linspace(0.01, 8.0, 800), compiler=find_compiler(), method="auto",
        rtol=1e-10, atol=1e-10, x_max=x_max,
    )  # fmt: skip
    assert runs.status[0] == "off-track" and runs.jacobians[0] > 0  # (at 1e-11 it would not switch before)
    assert abs(runs.t_reached[0] - t_event) < 1e-7
    np.testing.assert_allclose(runs.final[0], expected.y_events[0][0], rtol=0, atol=1e-7)


def test_auto_on_a_stiff_law_takes_a_small_fraction_of_dop853s_evaluations_and_converges():
    # Gains ten times the paper's in k2 and k4: a fast mode near -1100 1/s, which holds DOP853 at h ~ 5 ms
    # for all 10 s.  BDF takes over, and its error (against SciPy on the test's own model) shrinks with the
    # tolerance.
    law = pendulum.Unified(k1=2.0, k2=1400.0, k3=6.0, k4=600.0, c=3.0)
    x0, t = [0.1, 0.3, 0.0, 0.0], np.linspace(0.0, 10.0, 101)
    expected = reference(x0, t, law.vector()).y.T[1:]
    loop, errors = closed_loop_of(law), []
    for tol in (1e-6, 1e-8, 1e-10):
        kwargs = {"compiler": find_compiler(), "rtol": tol, "atol": tol}
        auto = adaptive.integrate_adaptive(loop, x0, law.vector(), PLANT.vector(), t[1:], method="auto", **kwargs)
        dop = adaptive.integrate_adaptive(loop, x0, law.vector(), PLANT.vector(), t[1:], method="dop853", **kwargs)
        assert auto.status[0] == "ok" and 1 <= auto.jacobians[0] <= 10
        assert auto.evaluations[0] < 0.1 * dop.evaluations[0]
        errors.append(np.abs(auto.states[0] - expected).max())
    assert errors[0] > errors[1] > errors[2] and errors[2] < 5e-8


def test_auto_runs_out_of_max_steps_inside_a_bdf_stretch_as_a_failed_run_with_its_outputs_up_to_there():
    # The stiff law of the test above switches to BDF after about 40 DOP853 steps; 120 steps end inside BDF.
    law = pendulum.Unified(k1=2.0, k2=1400.0, k3=6.0, k4=600.0, c=3.0)
    x0, t = [0.1, 0.3, 0.0, 0.0], np.linspace(0.0, 10.0, 1001)
    runs = adaptive.integrate_adaptive(
        closed_loop_of(law), x0, law.vector(), PLANT.vector(), t[1:], compiler=find_compiler(), method="auto",
        rtol=1e-8, atol=1e-8, max_steps=120,
    )  # fmt: skip
    assert runs.status[0] == "max_steps" and runs.jacobians[0] >= 1
    assert runs.accepted[0] + runs.rejected[0] == 120 and 0.0 < runs.t_reached[0] < 10.0
    before = t[1:] <= runs.t_reached[0]
    assert np.isnan(runs.states[0][~before]).all()
    expected = reference(x0, t, law.vector()).y.T[1:][before]
    np.testing.assert_allclose(runs.states[0][before], expected, rtol=0, atol=1e-6)


def test_auto_dense_output_between_bdf_steps_is_as_accurate_as_the_steps():
    # The BDF stretch of case 1 (t > 6 s, steps of 25-60 ms): the interpolating polynomial at the midpoint of a
    # step against SciPy started from the run's own state at the step's start, so that the global error of the
    # run does not enter; and the step's end point the same way.  Both are local errors of the size the
    # tolerance asks for.
    loop, gains, x0, tol = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector(), [0.01, math.pi, 0, 0], 1e-10
    steps = traced_run(loop, "auto", x0, gains, np.array([20.0]), tol).trace
    tail = steps[steps[:, 0] > 6.0][::10]
    # BDF's steps (the last one, cut to end at 20 s, aside), longer than the 10-20 ms DOP853 takes there
    assert np.diff(steps[steps[:, 0] > 6.0][:-1, 0]).min() > 0.02
    starts = [np.flatnonzero(steps[:, 0] == t)[0] for t in tail[:-1, 0]]
    midpoints = np.array([0.5 * (steps[k, 0] + steps[k + 1, 0]) for k in starts])
    runs = adaptive.integrate_adaptive(
        loop, x0, gains, PLANT.vector(), midpoints, compiler=find_compiler(), method="auto", rtol=tol, atol=tol
    )
    for k, t_mid, dense in zip(starts, midpoints, runs.states[0], strict=True):
        local = solve_ivp(
            lambda _t, s: ref.closed_loop(s, gains, PLANT.vector()), (steps[k, 0], steps[k + 1, 0]), steps[k, 1:5],
            method="DOP853", rtol=1e-13, atol=1e-13, t_eval=[t_mid, steps[k + 1, 0]],
        )  # fmt: skip
        scale = tol * (1.0 + np.abs(steps[k, 1:5]))
        assert np.all(np.abs(dense - local.y[:, 0]) < 3 * scale)
        assert np.all(np.abs(steps[k + 1, 1:5] - local.y[:, 1]) < 3 * scale)


def test_auto_batches_equal_single_runs_whatever_the_threads():
    loop, gains = closed_loop_of(pendulum.Unified()), pendulum.Unified().vector()
    rng = np.random.default_rng(4)
    x0 = np.column_stack([rng.uniform(-0.5, 0.5, 12), rng.uniform(-math.pi, math.pi, 12), np.zeros((12, 2))])
    t = np.linspace(0.5, 10.0, 20)
    kwargs = {"compiler": find_compiler(), "method": "auto", "rtol": 1e-8, "atol": 1e-8, "runaway": 100.0}
    one = adaptive.integrate_adaptive(loop, x0, gains, PLANT.vector(), t, threads=1, **kwargs)
    two = adaptive.integrate_adaptive(loop, x0, gains, PLANT.vector(), t, threads=2, **kwargs)
    np.testing.assert_array_equal(one.states, two.states)
    for i in (0, 5, 11):
        single = adaptive.integrate_adaptive(loop, x0[i], gains, PLANT.vector(), t, **kwargs)
        np.testing.assert_array_equal(single.states[0], one.states[i])
        assert single.status[0] == one.status[i]
