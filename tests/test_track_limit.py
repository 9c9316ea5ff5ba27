"""A track limit ``x_max`` in every simulator: a run stops where |x| first exceeds it, status "off-track".

The reference is SciPy's DOP853 at rtol = atol = 1e-12 with a terminal event x^2 - x_max^2 on the
hand-written plant and law (9) of tests/reference_model.py, not the package's own code.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.cli import main
from pendulum.simulation import STATUSES, find_compiler
from tests.reference_model import scalar_closed_loop

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="the adaptive methods need a C compiler")

GAINS, PLANT = pendulum.Unified().vector(), pendulum.Params().vector()
CASE_1 = [0.01, math.pi, 0.0, 0.0]
X_MAX, T_FINAL = 0.5, 3.0
# RK4 at dt = 1e-3 has a global error ~ C h^4 in the state; measured 1.3e-7 s in the event time of case 1
# (falling 15-16 fold per halving of dt, so it is RK4's error, not the event location's).
RK4_TIME, RK4_STATE = 5e-7, 1e-6


def reference(x0, t_final, x_max=None):
    """SciPy's DOP853 at tight tolerances, with a terminal event at the track's edge."""
    rhs = scalar_closed_loop(PLANT, GAINS)
    events = None
    if x_max is not None:

        def edge(t, s):
            return s[0] ** 2 - x_max**2

        edge.terminal = True
        events = edge
    return solve_ivp(rhs, (0.0, t_final), x0, method="DOP853", rtol=1e-12, atol=1e-12, events=events)


@pytest.fixture(scope="module")
def event():
    solution = reference(CASE_1, T_FINAL, X_MAX)
    assert solution.status == 1 and solution.t_events[0].size == 1  # the cart does leave the track
    return float(solution.t_events[0][0]), solution.y_events[0][0]


@pytest.fixture(scope="module")
def peak_x():
    """The largest |x| of case 1 over the run, by SciPy (a track beyond it is never left)."""
    return float(np.abs(reference(CASE_1, T_FINAL).y[0]).max())


@pytest.mark.parametrize(("method", "t_tol", "s_tol"), [("dop853", 1e-8, 1e-7), ("dopri5", 1e-8, 1e-7),
                                                        ("auto", 1e-8, 1e-7), ("cvodes", 1e-8, 1e-7),
                                                        ("rk4", RK4_TIME, RK4_STATE)])  # fmt: skip
def test_simulate_is_off_track_exactly_when_abs_x_first_exceeds_x_max(method, t_tol, s_tol, event):
    options = {"dt": 1e-3} if method == "rk4" else {"rtol": 1e-12, "atol": 1e-12}
    traj = pendulum.simulate(CASE_1, T_FINAL, method=method, n_points=301, x_max=X_MAX, **options)
    t_event, state_event = event
    assert traj.status == "off-track" and traj.x_max == X_MAX
    assert abs(traj.t[-1] - t_event) < t_tol
    np.testing.assert_allclose(traj.states[-1], state_event, rtol=0, atol=s_tol)
    assert abs(abs(traj.x[-1]) - X_MAX) < 1e-12  # on the edge
    assert np.all(traj.t[:-1] < traj.t[-1]) and np.all(np.abs(traj.x[:-1]) <= X_MAX)
    assert traj.t[-2] == pytest.approx(0.01 * math.floor(t_event / 0.01), abs=1e-12)  # the grid before the event
    assert traj.u.shape == traj.t.shape


@pytest.mark.parametrize(("method", "t_tol", "s_tol"), [("dop853", 1e-8, 1e-7), ("dopri5", 1e-8, 1e-7),
                                                        ("auto", 1e-8, 1e-7), ("rk4", RK4_TIME, RK4_STATE),
                                                        ("rk4-numpy", RK4_TIME, RK4_STATE)])  # fmt: skip
def test_simulate_batch_is_off_track_exactly_when_abs_x_first_exceeds_x_max(method, t_tol, s_tol, event):
    options = {} if method in ("rk4", "rk4-numpy") else {"rtol": 1e-12, "atol": 1e-12}
    result = pendulum.simulate_batch(CASE_1, T_FINAL, method=method, n_points=31, x_max=X_MAX, **options)
    t_event, state_event = event
    assert result.status.tolist() == ["off-track"] and result.x_max == X_MAX
    assert abs(result.info["t_off_track"][0] - t_event) < t_tol
    assert abs(result.info["t_reached"][0] - t_event) < t_tol
    np.testing.assert_allclose(result.final[0], state_event, rtol=0, atol=s_tol)
    after = result.t > result.info["t_off_track"][0]
    assert np.isnan(result.states[0, after]).all() and np.isfinite(result.states[0, ~after]).all()
    traj = result.trajectory(0)
    assert traj.status == "off-track" and traj.t[-1] == result.info["t_off_track"][0]


@pytest.mark.parametrize("method", ["dop853", "dopri5", "auto", "cvodes", "rk4"])
def test_simulate_on_a_track_wider_than_the_run_equals_the_run_without_a_track(method, peak_x):
    options = {"dt": 1e-3} if method == "rk4" else {}
    free = pendulum.simulate(CASE_1, T_FINAL, method=method, n_points=301, **options)
    wide = pendulum.simulate(CASE_1, T_FINAL, method=method, n_points=301, x_max=1.01 * peak_x, **options)
    assert wide.status == free.status != "off-track"
    np.testing.assert_array_equal(wide.t, free.t)
    np.testing.assert_array_equal(wide.states, free.states)


@pytest.mark.parametrize("method", ["dop853", "dopri5", "rk4", "rk4-numpy"])
def test_simulate_batch_on_a_track_wider_than_the_run_equals_the_run_without_a_track(method, peak_x):
    free = pendulum.simulate_batch(CASE_1, T_FINAL, method=method, n_points=31)
    wide = pendulum.simulate_batch(CASE_1, T_FINAL, method=method, n_points=31, x_max=1.01 * peak_x)
    assert wide.status.tolist() == free.status.tolist() != ["off-track"]
    np.testing.assert_array_equal(wide.states, free.states)
    np.testing.assert_array_equal(wide.final, free.final)
    assert np.isnan(wide.info["t_off_track"]).all()


@pytest.fixture(scope="module")
def mixed_starts():
    """12 starts, and SciPy's verdict on each over 2 s ("off-track" or "on"), once for the module.

    Hanging starts swing the cart far; small tilts from upright stay within 0.35 m; the last starts off the track.
    """
    rng = np.random.default_rng(7)
    x0 = np.zeros((12, 4))
    x0[:6, 0], x0[:6, 1] = rng.uniform(-0.02, 0.02, 6), math.pi
    x0[6:, 1] = rng.uniform(-0.05, 0.05, 6)
    x0[11, 0] = -0.6  # starts off the track
    expected = []
    for row in x0:
        solution = reference(row, 2.0, X_MAX) if abs(row[0]) <= X_MAX else None
        expected.append("off-track" if solution is None or solution.status == 1 else "on")
    return x0, expected


@pytest.mark.parametrize("method", ["dop853", "rk4", "rk4-numpy"])
def test_a_mixed_batch_gets_the_status_of_each_run_whatever_the_threads(method, mixed_starts):
    x0, expected = mixed_starts
    one = pendulum.simulate_batch(x0, 2.0, method=method, x_max=X_MAX, threads=1)
    two = pendulum.simulate_batch(x0, 2.0, method=method, x_max=X_MAX, threads=2)
    assert [s == "off-track" for s in one.status] == [e == "off-track" for e in expected]
    assert one.counts()["off-track"] == expected.count("off-track") == 7 and set(one.counts()) == set(STATUSES)
    np.testing.assert_array_equal(one.status, two.status)
    np.testing.assert_array_equal(one.final, two.final)
    np.testing.assert_array_equal(one.info["t_off_track"], two.info["t_off_track"])
    assert one.info["t_off_track"][11] == 0.0 and one.final[11].tolist() == x0[11].tolist()


BAD = [(0.0, "x_max"), (-1.0, "x_max"), (math.nan, "x_max"), ("0.5", "x_max"), (True, "x_max")]


@pytest.mark.parametrize(("value", "name"), BAD, ids=["zero", "negative", "nan", "string", "bool"])
@pytest.mark.parametrize("function", ["simulate", "simulate_batch", "integrate_adaptive"])
def test_a_bad_x_max_is_a_one_line_error_naming_it(function, value, name):
    from pendulum.model import closed_loop_of
    from pendulum.simulation import integrate_adaptive

    calls = {
        "simulate": lambda: pendulum.simulate(CASE_1, 0.1, x_max=value),
        "simulate_batch": lambda: pendulum.simulate_batch(CASE_1, 0.1, x_max=value),
        "integrate_adaptive": lambda: integrate_adaptive(
            closed_loop_of(pendulum.Unified()), CASE_1, GAINS, PLANT, [0.1], compiler=find_compiler(), x_max=value
        ),
    }
    with pytest.raises((ValueError, TypeError), match=name) as error:
        calls[function]()
    assert "\n" not in str(error.value)


def test_a_start_off_the_track_is_refused_by_simulate():
    with pytest.raises(ValueError, match="starts off the track"):
        pendulum.simulate([0.6, 0.0, 0.0, 0.0], 0.1, x_max=X_MAX)


@pytest.mark.parametrize("raw", ["0", "-1", "nan", "abc", "inf"])
def test_bad_cli_x_max_exits_2_with_one_line(capsys, raw):
    assert main(["simulate", f"--x-max={raw}", "--t-final", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--x-max" in err, err


@pytest.mark.parametrize("json_output", [True, False])
def test_cli_reports_the_status_and_the_event_time(capsys, event, json_output):
    import json

    argv = ["simulate", "--case", "1", "--t-final", "3", "--x-max", "0.5"] + (["--json"] if json_output else [])
    assert main(argv) == 0
    out = capsys.readouterr().out
    if json_output:
        report = json.loads(out)
        assert report["status"] == "off-track" and report["x_max"] == 0.5
        # the command's default tolerances (rtol = atol = 1e-8) place the event within ~3e-8 s of SciPy's at 1e-12
        assert report["t_off_track"] == pytest.approx(event[0], abs=1e-7)
    else:
        assert "off-track" in out and f"{event[0]:.5g}" in out


def test_cvodes_on_a_coarse_output_grid_finds_the_first_crossing_inside_an_interval():
    # Outputs 1.5 s apart: the cart reaches +0.7 m at about 0.28 s and is far on the other side (x < -0.7 m)
    # by 1.5 s; the crossing to find is the first one, inside the first interval, not a later one.
    x_max = 0.7
    expected = reference(CASE_1, T_FINAL, x_max)
    t_event = float(expected.t_events[0][0])
    assert 0.0 < t_event < 1.5 and expected.y_events[0][0][0] > 0
    traj = pendulum.simulate(CASE_1, T_FINAL, method="cvodes", rtol=1e-12, atol=1e-12, n_points=3, x_max=x_max)
    assert traj.status == "off-track" and traj.t.tolist()[:1] == [0.0] and len(traj.t) == 2
    assert abs(traj.t[-1] - t_event) < 1e-8
    np.testing.assert_allclose(traj.states[-1], expected.y_events[0][0], rtol=0, atol=1e-7)
