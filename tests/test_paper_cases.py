"""The claims of Section IV about the two simulated cases, checked on the simulation.

Each test states a claim of the paper and asserts what the simulation shows
(CVODES at rtol = atol = 1e-10; the metrics are defined in pendulum.metrics).
Where the simulation disagrees with the paper's wording, the test asserts the
simulation, and the README's findings say so.
"""

import math

import numpy as np
import pytest

import pendulum


@pytest.fixture(scope="module")
def runs():
    """Both cases over 30 s on a 1 ms output grid."""
    out = {}
    for number in (1, 2):
        case = pendulum.paper_case(number)
        traj = pendulum.simulate(case.x0, 30.0, params=case.params, controller=case.controller, rtol=1e-10,
                                 atol=1e-10, n_points=30_001)
        out[number] = (case, traj, traj.metrics())
    return out


def test_the_cases_are_the_papers(runs):
    for number, x_ref in ((1, 0.0), (2, 3.0)):
        case, _, _ = runs[number]
        assert case.x0 == (0.01, math.pi, 0.0, 0.0)
        assert (case.controller.k1, case.controller.k2, case.controller.k3, case.controller.k4) == (2, 140, 6, 60)
        assert case.controller.c == 3 and case.controller.x_ref == x_ref
        assert case.params == pendulum.Params(M=1, m=1, l=0.3, beta=1e-4, g=9.81)


@pytest.mark.parametrize("number", [1, 2])
def test_claim_swing_up_finishes_in_less_than_2_s_holds(runs, number):
    # simulation: 1.24 s (case 1) and 1.20 s (case 2)
    _, _, metrics = runs[number]
    assert metrics.swing_up_time < 2.0
    assert metrics.swing_up_time == pytest.approx({1: 1.24, 2: 1.20}[number], abs=0.01)


@pytest.mark.parametrize("number", [1, 2])
def test_claim_at_most_two_oscillations_holds(runs, number):
    # Two pumping swings before swing-up, then one swing through upright larger than 1 degree
    # (0.056 rad in case 1, 0.026 rad in case 2) before the slow convergence.
    _, _, metrics = runs[number]
    assert metrics.swing_reversals == 2
    assert metrics.oscillations == 1


@pytest.mark.parametrize("number", [1, 2])
def test_claim_final_displacement_at_the_command_holds_within_5_cm_by_30_s(runs, number):
    case, traj, metrics = runs[number]
    x_ref = case.controller.x_ref
    assert abs(metrics.final_x_error) < 0.05
    error = np.abs(traj.x - x_ref)
    # but only slowly: the slow complex pair of the upright linearisation (about -0.26 +- 0.39j)
    # keeps |x - x_ref| above 5 cm until t = 17.4 s (case 1) and 19.2 s (case 2)
    entered = traj.t[np.nonzero(error >= 0.05)[0][-1] + 1]
    assert entered == pytest.approx({1: 17.41, 2: 19.20}[number], abs=0.05)
    assert error[traj.t >= 20.0].max() < 0.05


@pytest.mark.parametrize(("number", "turns"), [(1, 1), (2, 0)])
def test_claim_upright_reached_holds_case_1_after_one_full_turn(runs, number, turns):
    # Section IV says case 1 "returns exactly to the initial position with the stick up inverted";
    # the pendulum ends upright, in case 1 at theta = 2 pi (one full turn), in case 2 at theta = 0.
    _, traj, metrics = runs[number]
    assert abs(metrics.final_theta_error) < 1e-3
    assert abs(traj.states[-1, 3]) < 1e-3 and abs(traj.states[-1, 2]) < 1e-2
    assert metrics.turns == turns


def test_claim_small_overshoots_case_1_cart_travels_2_m_from_the_origin_after_swing_up(runs):
    # The paper: "small overshoots are observed after swing up".  The simulation: after swing-up
    # (x = -1.13 m at 1.24 s) the cart keeps going to x = -2.08 m at t = 5.1 s, then overshoots the
    # origin by 0.26 m.  For a 0 m command the excursion is 2 m, not small.
    _, traj, metrics = runs[1]
    assert metrics.peak_deviation == pytest.approx(2.08, abs=0.01)
    assert traj.t[np.argmin(traj.x)] == pytest.approx(5.07, abs=0.05)
    assert metrics.overshoot == pytest.approx(0.26, abs=0.01)


def test_claim_small_overshoots_case_2_cart_overshoots_3_m_by_0_55_m(runs):
    # Case 2: the cart first runs the wrong way (x = -0.82 m at 0.37 s), is at x = -0.37 m at 2.3 s,
    # after swing-up, and then overshoots the 3 m command by 0.55 m (18 %) at t = 9.2 s.
    _, traj, metrics = runs[2]
    assert traj.x.min() == pytest.approx(-0.82, abs=0.01)
    assert metrics.overshoot == pytest.approx(0.55, abs=0.01)
    assert traj.t[np.argmax(traj.x)] == pytest.approx(9.25, abs=0.05)


@pytest.mark.parametrize("number", [1, 2])
def test_claim_feasible_velocities_with_peaks_of_6_m_per_s_and_11_rad_per_s(runs, number):
    # The paper calls the velocities feasible; the simulation needs up to ~490 N of force for it.
    _, _, metrics = runs[number]
    assert metrics.peak_xdot < 7.0 and metrics.peak_thetadot < 11.5
    assert 400.0 < metrics.peak_u < 500.0
