"""The claims of Section IV about the two simulated cases, checked against an independent reference.

The reference (tests/reference_metrics.py) integrates the hand-written model of
tests/reference_model.py with SciPy's DOP853 at rtol = atol = 1e-12 and computes every metric
again from its documented definition (pendulum/simulation/_metrics.py), in continuous time on
the dense output, without calling pendulum.  Three kinds of test:

- the project's metrics of each case (``simulate(...).metrics()``, CVODES at rtol = atol = 1e-10
  on a 1 ms grid, as the README states) agree with the reference's, within what the output
  grid and the integration error allow (:func:`tests.reference_metrics.grid_bounds` says why);
- each claim of the paper, on the reference, with the paper's own threshold where it gives one;
- the numbers the README quotes, on the reference, to the digits quoted.
"""

import math

import numpy as np
import pytest

import pendulum
from pendulum.simulation import METRIC_NAMES, compute_metrics
from tests.reference_metrics import (
    GAINS,
    PLANT,
    STATE_ERROR,
    T_FINAL,
    X0,
    X_REF,
    grid_bounds,
    last_crossing,
    peak,
    reference_metrics,
    solve_reference,
    swings_through_upright,
)

N_POINTS = 30_001  # a 1 ms output grid over the 30 s


@pytest.fixture(scope="module")
def reference():
    """Both cases on the reference: {number: (Reference, {metric: Event})}; about 3 s each."""
    out = {}
    for number in (1, 2):
        solution = solve_reference(number, n_points=N_POINTS)
        out[number] = (solution, reference_metrics(solution))
    return out


@pytest.fixture(scope="module")
def runs():
    """Both cases simulated by the project over 30 s on the 1 ms grid."""
    out = {}
    for number in (1, 2):
        case = pendulum.paper_case(number)
        traj = pendulum.simulate(
            case.x0,
            case.t_final,
            params=case.params,
            controller=case.controller,
            rtol=1e-10,
            atol=1e-10,
            n_points=N_POINTS,
        )
        # on the output grid, as the bounds below assume (the grid-free metrics: tests/test_grid_free_metrics.py)
        grid = compute_metrics(traj.t, traj.states, traj.u, x_ref=case.controller.x_ref)
        out[number] = (case, traj, grid)
    return out


def test_the_cases_are_the_papers_and_the_references(runs):
    for number, x_ref in ((1, 0.0), (2, 3.0)):
        case, _, _ = runs[number]
        assert case.x0 == (0.01, math.pi, 0.0, 0.0) == X0
        assert case.t_final == 30.0 == T_FINAL
        controller = case.controller
        assert (controller.k1, controller.k2, controller.k3, controller.k4, controller.c) == (2, 140, 6, 60, 3) == GAINS
        assert controller.x_ref == x_ref == X_REF[number]
        assert case.params == pendulum.Params(M=1, m=1, l=0.3, beta=1e-4, g=9.81)
        p = case.params
        assert (p.M, p.m, p.l, p.g, p.beta) == tuple(PLANT[:5])
        assert p.J == pytest.approx(PLANT[5], rel=1e-15)  # m l^2 / 3


# --- the project against the reference -------------------------------------------------------------


@pytest.mark.parametrize("number", [1, 2])
def test_the_run_is_within_the_state_error_the_metric_bounds_allow(runs, reference, number):
    # grid_bounds widens each interval by STATE_ERROR (taken from tests/test_simulate.py); check it holds here.
    _, traj, _ = runs[number]
    solution, _ = reference[number]
    np.testing.assert_array_equal(traj.t, solution.t)
    error = np.abs(traj.states - solution.states).max(axis=0)
    assert np.all(error <= STATE_ERROR), f"max error per state {error}"


def test_the_reference_computes_every_metric_of_the_project(reference):
    assert set(reference[1][1]) == set(METRIC_NAMES)


METRICS = list(METRIC_NAMES)


@pytest.mark.parametrize("name", METRICS)
@pytest.mark.parametrize("number", [1, 2])
def test_project_metric_agrees_with_the_reference_within_one_output_spacing(runs, reference, number, name):
    # Crossing times (swing-up, settling): the project's value is the first output time after the
    # reference's crossing, so in (t, t + dt] with dt = 1 ms.  Peaks: at most the reference's peak, at
    # least the lowest value within one spacing of it.  Counts: equal.  Values at T: to the run's error.
    _, traj, metrics = runs[number]
    solution, events = reference[number]
    value, expected = getattr(metrics, name), events[name].value
    lo, hi = grid_bounds(solution, events[name], traj.t[1] - traj.t[0])
    if math.isnan(expected):
        assert math.isnan(value)
    else:
        assert lo <= value <= hi, f"{name}: project {value!r}, reference {expected!r}, bounds [{lo!r}, {hi!r}]"


# --- the paper's claims, on the reference ----------------------------------------------------------


@pytest.mark.parametrize("number", [1, 2])
def test_claim_swing_up_finishes_in_less_than_2_s_holds(reference, number):
    # "the swing up period that is quickly finished in less than 2s"
    _, events = reference[number]
    assert events["swing_up_time"].value < 2.0


@pytest.mark.parametrize("number", [1, 2])
def test_claim_at_most_two_oscillations_holds(reference, number):
    # "at most two oscillations ... before its slower convergence": swings through upright larger than
    # 1 degree after swing-up (the metric's default threshold; the paper gives none).
    _, events = reference[number]
    assert 0 <= events["oscillations"].value <= 2


@pytest.mark.parametrize("number", [1, 2])
def test_claim_final_displacement_on_the_command_holds_within_5_cm_by_30_s(reference, number):
    # "the final displacements are on the command values"; the paper gives no tolerance, 5 cm is ours.
    _, events = reference[number]
    assert abs(events["final_x_error"].value) < 0.05


@pytest.mark.parametrize("number", [1, 2])
def test_claim_upright_reached_holds_case_1_after_one_full_turn(reference, number):
    # Case 1 "returns exactly to the initial position with the stick up inverted"; both cases end upright
    # and at rest (tolerances ours), case 1 at theta = 2 pi (one full turn), case 2 at theta = 0.
    solution, events = reference[number]
    assert abs(events["final_theta_error"].value) < 1e-3
    end = solution.state(T_FINAL)
    assert abs(end[2]) < 1e-2 and abs(end[3]) < 1e-3
    assert events["turns"].value == {1: 1, 2: 0}[number]


def test_claim_small_overshoots_does_not_hold_for_case_1_the_cart_travels_2_m_after_swing_up(reference):
    # "small overshoots are observed after swing up": for a 0 m command, the cart goes more than 2 m
    # from the origin after swing-up (x = -2.08 m), almost seven pendulum lengths.
    _, events = reference[1]
    assert events["peak_deviation"].value > 2.0


# --- the README's numbers, on the reference --------------------------------------------------------


def _t_swing(events):
    return events["swing_up_time"].value


def _x(s):
    return s[..., 0]


def _minus_x(s):
    return -s[..., 0]


QUANTITIES = {
    "swing_up_time": lambda r, e: e["swing_up_time"].value,
    "swing_reversals": lambda r, e: e["swing_reversals"].value,
    "oscillations": lambda r, e: e["oscillations"].value,
    "first swing through upright": lambda r, e: swings_through_upright(r, _t_swing(e))[0],
    "second swing through upright": lambda r, e: swings_through_upright(r, _t_swing(e))[1],
    "third swing through upright": lambda r, e: swings_through_upright(r, _t_swing(e))[2],
    "|e_x| at 30 s": lambda r, e: abs(e["final_x_error"].value),
    "|e_x| at 10 s": lambda r, e: abs(r.state(10.0)[0] - r.x_ref),
    "within 5 cm from": lambda r, e: last_crossing(r, lambda s: np.abs(s[..., 0] - r.x_ref) - 0.05),
    "settling_time_x": lambda r, e: e["settling_time_x"].value,
    "x at swing-up": lambda r, e: r.state(_t_swing(e))[0],
    "max x before swing-up": lambda r, e: peak(r, _x, 0.0, _t_swing(e))[1],
    "min x": lambda r, e: -peak(r, _minus_x, 0.0, T_FINAL)[1],
    "min x after swing-up": lambda r, e: -peak(r, _minus_x, _t_swing(e), T_FINAL)[1],
    "time of min x after swing-up": lambda r, e: peak(r, _minus_x, _t_swing(e), T_FINAL)[0],
    "peak_deviation": lambda r, e: e["peak_deviation"].value,
    "overshoot": lambda r, e: e["overshoot"].value,
    "overshoot, % of the command": lambda r, e: 100 * e["overshoot"].value / r.x_ref,
    "time of max x after swing-up": lambda r, e: peak(r, _x, _t_swing(e), T_FINAL)[0],
    "turns": lambda r, e: e["turns"].value,
    "peak_xdot": lambda r, e: e["peak_xdot"].value,
    "peak_thetadot": lambda r, e: e["peak_thetadot"].value,
    "peak_u": lambda r, e: e["peak_u"].value,
}


# (case, quantity, the README's number, its decimals), from "Simulation of Section IV's two cases".
README = [
    (1, "swing_up_time", 1.24, 2),
    (2, "swing_up_time", 1.19, 2),  # the README said 1.20 s (a 15 ms grid); corrected
    (1, "swing_up_time", 1.239, 3),
    (2, "swing_up_time", 1.192, 3),
    (1, "swing_reversals", 2, 0),
    (2, "swing_reversals", 2, 0),
    (1, "oscillations", 1, 0),
    (2, "oscillations", 1, 0),
    (1, "first swing through upright", 0.056, 3),
    (2, "first swing through upright", 0.026, 3),
    (1, "second swing through upright", 0.012, 3),
    (1, "third swing through upright", 0.0016, 4),
    (1, "|e_x| at 30 s", 0.0039, 4),
    (2, "|e_x| at 30 s", 0.0011, 4),
    (1, "|e_x| at 10 s", 0.17, 2),
    (2, "|e_x| at 10 s", 0.52, 2),
    (1, "within 5 cm from", 17.41, 2),
    (2, "within 5 cm from", 19.20, 2),
    (1, "settling_time_x", 17.6, 1),
    (2, "settling_time_x", 13.8, 1),
    (1, "x at swing-up", -1.13, 2),
    (1, "max x before swing-up", 0.79, 2),
    (1, "peak_deviation", 2.08, 2),
    (1, "time of min x after swing-up", 5.1, 1),
    (1, "overshoot", 0.26, 2),
    (2, "min x", -0.82, 2),
    # The README said "-0.37 m after swing-up"; it now says +1.41 m at swing-up, turning back at -0.37 m.
    (2, "x at swing-up", 1.41, 2),
    (2, "min x after swing-up", -0.37, 2),
    (2, "time of min x after swing-up", 2.34, 2),
    (2, "overshoot", 0.55, 2),
    (2, "overshoot, % of the command", 18, 0),
    (2, "time of max x after swing-up", 9.2, 1),
    (1, "turns", 1, 0),
    (2, "turns", 0, 0),
    (1, "peak_xdot", 6.0, 1),
    (2, "peak_xdot", 6.4, 1),
    (1, "peak_thetadot", 10.2, 1),
    (2, "peak_thetadot", 10.9, 1),
    (1, "peak_u", 443, 0),
    (2, "peak_u", 491, 0),
]


@pytest.mark.parametrize(("number", "quantity", "quoted", "decimals"), README)
def test_readme_number_is_the_reference_to_the_digits_quoted(reference, number, quantity, quoted, decimals):
    solution, events = reference[number]
    value = QUANTITIES[quantity](solution, events)
    assert abs(value - quoted) <= 0.5 * 10.0**-decimals, f"case {number}, {quantity}: reference {value!r}"


def test_case_2_cart_is_at_plus_1_41_m_at_swing_up(reference):
    # The correction of the README's "-0.37 m after swing-up".
    solution, events = reference[2]
    assert solution.state(events["swing_up_time"].value)[0] == pytest.approx(1.41, abs=0.005)
