"""The corrected sentences of the findings (README, docs/findings.rst, the gallery), each against SciPy.

Every reference here integrates a right-hand side written in this file from eqs. (1)-(2) and law (9)
(checked against tests/reference_model.py) with SciPy's DOP853, and judges the end state with the
thresholds of :class:`pendulum.Tolerance` written again here: converged when at the horizon
``|x - x_ref| <= 0.5`` m, ``|wrap(theta)| <= 0.05`` rad, ``|xdot| <= 0.5`` m/s and
``|thetadot| <= 0.5`` rad/s; diverged as soon as ``|x - x_ref|`` or ``|xdot|`` exceeds 100; unsettled
otherwise.  The swing-up time is the first time after which ``|wrap(theta)| < pi/2`` for the rest
of the run (pendulum/simulation/_metrics.py), here on a 1 ms grid.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum import Params, Unified
from pendulum.studies._runs import RunSettings, simulator_method
from tests import reference_model
from tests.test_energy_lqr import Q_DEFAULT, R_DEFAULT, HybridReference, scipy_lqr

ROOT = Path(__file__).resolve().parent.parent
HANGING = (0.01, math.pi, 0.0, 0.0)  # the paper's start (Section IV)
GAINS = (2.0, 140.0, 6.0, 60.0, 3.0, 0.0)  # k1..k4, c, x_ref: the paper's case 1
PAPER = (1.0, 1.0, 0.3, 9.81, 1e-4, 0.03)  # M, m, l, g, beta, J = m l^2 / 3
# pendulum.Tolerance's defaults, written again (test_the_quoted_definitions_... checks the docs quote these)
TOL_X, TOL_THETA, TOL_XDOT, TOL_THETADOT, RUNAWAY = 0.5, 0.05, 0.5, 0.5, 100.0
# How every study runs: RunSettings' method (None: the package's default), rtol 1e-7 and atol 1e-8, as the studies
# pass them to simulate_batch (pendulum/studies/_runs.py, simulator_method).
STUDY = dict(method=simulator_method(RunSettings().method)[0], rtol=1e-7, atol=1e-8)


rhs = reference_model.scalar_closed_loop  # eqs. (1)-(2) under law (9), one state at a time


def wrap(theta):
    return (np.asarray(theta) + np.pi) % (2 * np.pi) - np.pi


class Run:
    """One DOP853 run of :func:`rhs` to ``t_final``, stopped when |x - x_ref| or |xdot| passes RUNAWAY."""

    def __init__(self, x0, t_final, params=PAPER, u_max=None, tol=1e-10):
        def runaway(_t, s):
            return RUNAWAY - max(abs(s[0] - GAINS[5]), abs(s[2]))

        runaway.terminal = True
        self.solution = solve_ivp(
            rhs(params, GAINS, u_max=u_max), (0.0, t_final), x0, method="DOP853", rtol=tol, atol=tol,
            dense_output=True, events=runaway,
        )  # fmt: skip
        assert self.solution.status in (0, 1), self.solution.message
        self.t_end = float(self.solution.t[-1])
        self.ran_away = self.solution.status == 1

    def state(self, t):
        return self.solution.sol(t)

    def ratio(self, t):
        """Largest state error at ``t`` over its Tolerance threshold: <= 1 is within the Tolerance."""
        x, th, xd, thd = self.state(t)
        return max(abs(x - GAINS[5]) / TOL_X, abs(wrap(th)) / TOL_THETA, abs(xd) / TOL_XDOT, abs(thd) / TOL_THETADOT)

    def status(self, t):
        if self.ran_away and self.t_end <= t:
            return "diverged"
        return "converged" if self.ratio(t) <= 1.0 else "unsettled"

    def swing_up_time(self, t_final, dt=1e-3):
        """First time on a ``dt`` grid after which |wrap(theta)| < pi/2 up to ``t_final``; NaN if never."""
        t = np.linspace(0.0, t_final, round(t_final / dt) + 1)
        outside = np.flatnonzero(np.abs(wrap(self.state(t)[1])) >= np.pi / 2)
        if outside.size == 0:
            return 0.0
        return float(t[outside[-1] + 1]) if outside[-1] + 1 < t.size else math.nan

    def peak_x(self, t_final, dt=1e-3):
        t = np.linspace(0.0, t_final, round(t_final / dt) + 1)
        return float(np.abs(self.state(t)[0]).max())


def test_the_paper_plant_and_gains_are_the_products_defaults():
    assert Params().vector().tolist() == pytest.approx(PAPER) and Unified().vector().tolist() == list(GAINS)


def product_status(x0, t_final, **kwargs):
    """The status a study gives the run (simulate_batch at the studies' settings)."""
    return str(pendulum.simulate_batch(np.atleast_2d(x0), t_final, **STUDY, **kwargs).status[0])


# --- findings, "A force limit does not stop the swing-up": 7 N is unsettled at 30 s, not a failure ---------


@pytest.fixture(scope="session")
def clipped_at_7():
    return Run(HANGING, 60.0, u_max=7.0)


def test_at_7_newtons_the_swing_up_comes_at_26_4_s_unsettled_at_30_s_and_converged_by_60_s(clipped_at_7):
    run = clipped_at_7
    assert not run.ran_away
    assert run.swing_up_time(60.0) == pytest.approx(26.4, abs=0.05)
    x, th, xd, _ = run.state(30.0)
    assert run.status(30.0) == "unsettled" and abs(wrap(th)) < 0.06  # 3.6 s after the swing-up, nearly upright ...
    assert x == pytest.approx(6.1, abs=0.05) and xd == pytest.approx(-1.5, abs=0.05)  # ... the cart 6.1 m off, 1.5 m/s
    assert run.status(60.0) == "converged" and run.ratio(60.0) < 0.1  # far inside the Tolerance, not near it
    # the product agrees: the study's verdict at 30 s is "unsettled", at 60 s "converged"
    assert product_status(HANGING, 30.0, u_max=7.0) == "unsettled"
    assert product_status(HANGING, 60.0, u_max=7.0) == "converged"


def test_at_5_newtons_the_swing_up_comes_at_65_5_s_and_converges_by_120_s():
    run = Run(HANGING, 120.0, u_max=5.0)
    assert not run.ran_away and run.status(120.0) == "converged" and run.ratio(120.0) < 0.1
    assert run.status(60.0) == "unsettled"
    assert run.swing_up_time(120.0) == pytest.approx(65.5, abs=0.1)  # this long a run agrees only to ~0.1 s


@pytest.mark.parametrize("u_max, t_runaway", [(4.5, 122.0), (2.0, 182.0)])
def test_at_4_5_and_2_newtons_the_pendulum_never_stays_up_and_the_cart_runs_past_100_m(u_max, t_runaway):
    # rtol 1e-8: the runaway time agrees with DOP853 at 1e-10 to 0.01 s (121.973 / 181.977 s), at a third of the cost
    run = Run(HANGING, 300.0, u_max=u_max, tol=1e-8)
    assert run.ran_away and run.t_end == pytest.approx(t_runaway, abs=0.5)
    t = np.linspace(0.0, run.t_end, round(run.t_end / 1e-3) + 1)
    up = np.abs(wrap(run.state(t)[1])) < np.pi / 2
    edges = np.flatnonzero(np.diff(np.concatenate([[0], up.astype(int), [0]])))  # starts and ends of stretches up
    assert (np.diff(edges)[::2] * 1e-3).max() < 1.3  # above horizontal for at most 1.3 s at a time


# --- findings: the cart's travel is named at the limits study's exact forces -------------------------------


@pytest.mark.parametrize(
    "u_max, peak",
    [(40.0, 15.6), *((float(np.geomspace(10.0, 500.0, 15)[i]), peak) for i, peak in ((5, 21.6), (6, 13.3), (7, 30.8)))],
    ids=["40.0N", "40.44N", "53.47N", "70.71N"],
)
def test_the_carts_peak_travel_over_30_s_at_40_0_and_at_the_limits_studys_40_44_53_47_and_70_71_newtons(u_max, peak):
    # the limits study's values are geomspace(10, 500, 15); 40.0 N is not one of them
    run = Run(HANGING, 30.0, u_max=u_max)
    assert run.status(30.0) == "converged"
    assert run.peak_x(30.0) == pytest.approx(peak, abs=0.05)


# --- findings: a 20 % heavier pendulum through the API ------------------------------------------------------


def test_a_20_percent_heavier_pendulum_through_the_api_swings_up_and_is_caught_by_the_energy_lqr():
    # EnergyLQR() is designed for the 1 kg pendulum (K, P, rho), but its swing-up (PFL force and E_p) uses the
    # plant it is simulated on: here the 1.2 kg one.  The reference writes that case again: PFL and E_p on the
    # true plant, K and P from SciPy's Riccati solver on the 1 kg plant.  (The other case, the swing-up's model
    # kept at 1 kg, never reaches the catch: tests/test_energy_lqr.py.)
    true = Params(m=1.2).vector()
    reference = HybridReference(true)  # the law knows the true plant ...
    reference.K, reference.P = scipy_lqr(Params().vector(), Q_DEFAULT, R_DEFAULT)  # ... but the LQR is for 1 kg
    reference.rho = reference.P[1, 1] * 0.3**2
    t = np.linspace(0.0, 30.0, 3001)
    states, t_catch, _, _ = reference.solve(np.array(HANGING), 30.0, t)
    assert t_catch == pytest.approx(1.66, abs=0.01)
    assert np.abs(wrap(states[t >= t_catch, 1])).max() < math.pi / 2
    np.testing.assert_allclose([states[-1, 0], wrap(states[-1, 1]), *states[-1, 2:]], 0.0, atol=1e-6)
    controller = pendulum.EnergyLQR()
    traj = pendulum.simulate(
        HANGING, 30.0, params=Params(m=1.2), controller=controller, n_points=3001, rtol=1e-10, atol=1e-10
    )
    assert traj.metrics().swing_up_time == pytest.approx(1.42, abs=0.011)
    np.testing.assert_allclose(traj.states, states, rtol=0, atol=1e-4)
    assert product_status(HANGING, 30.0, params=Params(m=1.2), controller=controller) == "converged"


# --- findings, robustness: the 68 failures are short, light pendulums and long, heavy ones -----------------

L_GRID = 0.3 * np.linspace(0.5, 1.5, 21)  # the study's 21 values of l (+-50 %)


def plant(M, m, l):
    return (M, m, l, 9.81, 1e-4, m * l * l / 3)


@pytest.mark.parametrize(
    "M, m, l, status",
    [
        (0.5, 0.6, 0.165, "diverged"),  # short and light, on the face M = 0.5
        (0.5, 0.6, 0.3, "converged"),  # the same face, nominal l
        (1.5, 1.5, 0.42, "diverged"),  # long and heavy, on the corner M = m = 1.5
        (1.5, 1.5, 0.3, "converged"),  # the same corner, nominal l
    ],
)
def test_robustness_cells_from_the_clusters_and_between_them_match_scipy(M, m, l, status):
    run = Run(HANGING, 30.0, params=plant(M, m, l))
    assert run.status(30.0) == status
    if status == "converged":
        assert run.ratio(30.0) < 0.5  # far from a threshold
    else:
        assert run.t_end < 5.0  # runs away early, not near the horizon
    assert product_status(HANGING, 30.0, plants=np.array([plant(M, m, l)])) == status


@pytest.mark.parametrize("M, m", [(0.5, 0.6), (1.5, 1.5)], ids=["short-light-face", "long-heavy-corner"])
def test_along_l_the_study_fails_only_at_the_shortest_two_or_longest_five_lengths(M, m):
    plants = np.array([plant(M, m, l) for l in L_GRID])
    status = pendulum.simulate_batch(np.tile(HANGING, (21, 1)), 30.0, plants=plants, **STUDY).status
    failed = L_GRID[status != "converged"]
    assert failed.size > 0 and ((failed <= 0.165 + 1e-9) | (failed >= 0.39 - 1e-9)).all(), failed


# --- the gallery's basin and the README's: at 10 s most "unsettled" runs have swung up -----------------------


@pytest.mark.parametrize(
    "theta0, thetadot0, pendulum_settled",
    [(-0.65 * math.pi, 3.5, True), (-0.55 * math.pi, 3.0, True), (-0.7 * math.pi, 1.5, False)],
)
def test_a_basin_start_unsettled_at_10_s_has_swung_up_with_the_cart_still_moving_and_converges_by_30_s(
    theta0, thetadot0, pendulum_settled
):
    # cells of the 41 x 41 gallery grid (theta0 in steps of pi/20, thetadot0 of 0.5 rad/s)
    x0 = (0.0, theta0, 0.0, thetadot0)
    assert product_status(x0, 10.0) == "unsettled" and product_status(x0, 30.0) == "converged"
    run = Run(x0, 30.0)
    swing = run.swing_up_time(10.0)
    assert swing < 5.0  # swung up in the first half of the 10 s
    t = np.linspace(swing, 30.0, 5001)
    assert np.abs(wrap(run.state(t)[1])).max() < math.pi / 2  # and stays up to 30 s
    x, th, _, thd = run.state(10.0)
    assert abs(x) > 2 * TOL_X  # the cart far outside the Tolerance at 10 s, still on its way back
    pendulum_ratio = max(abs(wrap(th)) / TOL_THETA, abs(thd) / TOL_THETADOT)
    assert pendulum_ratio < 0.5 if pendulum_settled else pendulum_ratio > 2  # the pendulum within it, or not yet
    assert run.status(10.0) == "unsettled" and run.status(30.0) == "converged"


# --- the definitions the numbers depend on are quoted as the code has them -----------------------------------


def test_the_quoted_definitions_match_the_tolerance_and_horizon_of_the_code():
    tolerance = pendulum.Tolerance()
    assert (tolerance.x, tolerance.theta, tolerance.xdot, tolerance.thetadot, tolerance.runaway) == (
        TOL_X, TOL_THETA, TOL_XDOT, TOL_THETADOT, RUNAWAY,
    )  # fmt: skip
    settings = RunSettings()
    assert settings.t_final == 30.0 and (settings.rtol, settings.atol) == (STUDY["rtol"], STUDY["atol"])
    readme = (ROOT / "README.md").read_text()
    findings = (ROOT / "docs" / "findings.rst").read_text()
    for text in (readme, findings):
        flat = re.sub(r"\s+", " ", text.replace("`", ""))  # rst math: ":math:`... \\le 0.5` m"
        for quoted in ("0.5 m", "0.05 rad", "0.5 m/s", "0.5 rad/s", "100 m", "pi/2", "30 s"):
            assert quoted in flat, quoted
