"""The studies evaluate a controller's own law, whatever its CasADi Function is called.

Each study's ``peak_force`` and ``status`` are held against a SciPy DOP853 integration of the closed
loop with the law written here and the plant of eqs. (1)-(2) of tests/reference_model.py; neither
shares code with pendulum's simulators or its force evaluation.
"""

import functools

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.studies import RunSettings, basin
from tests import reference_model as ref

PLANT = pendulum.Params()
GAINS = pendulum.Unified().vector()  # [k1, k2, k3, k4, c, x_ref] = [2, 140, 6, 60, 3, 0]
T_FINAL = 20.0
OUTPUT_DT = 0.02  # the studies' default output grid, on which peak_force is sampled
PLANE = {"theta0": (-0.5, 0.5), "thetadot0": (-2.0, 2.0)}  # well inside the basin: no cell near its edge


def unified_law(s, k, sin=np.sin):
    """Law (9): k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot."""
    return k[0] * (s[0] - k[5]) + k[1] * sin(s[1]) + (k[2] - k[4] * s[3] ** 2) * s[2] + k[3] * s[3]


def other_law(s, k, sin=np.sin):
    """A 6-gain law that is not (9): c multiplies theta, not thetadot^2 xdot."""
    return k[0] * (s[0] - k[5]) + k[1] * sin(s[1]) + k[2] * s[2] + k[3] * s[3] + k[4] * s[1]


def casadi_law(name, law):
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 6), ca.SX.sym("params", 6)
    return ca.Function(name, [state, gains, params], [law(state, gains, sin=ca.sin)])


def plant(s, u):
    """[xddot, thetaddot] of eqs. (1)-(2) for PLANT (tests/reference_model.py, in plain floats)."""
    return ref.scalar_accelerations(s, u, PLANT.vector().tolist())


@functools.cache
def scipy_peak_and_end(law, x0, u_max=None):
    """DOP853 at 1e-10 from the tuple ``x0`` -> (max |u| on the studies' output grid, end state)."""

    def force(s):
        u = law(s, GAINS)
        return u if u_max is None else np.clip(u, -u_max, u_max)

    def f(_t, s):
        return [s[2], s[3], *plant(s, float(force(s)))]

    t = np.linspace(0.0, T_FINAL, round(T_FINAL / OUTPUT_DT) + 1)
    sol = solve_ivp(f, (0.0, T_FINAL), x0, method="DOP853", rtol=1e-10, atol=1e-10, t_eval=t)
    assert sol.success
    return float(np.max(np.abs(force(sol.y)))), sol.y[:, -1]


def expected_cells(law, u_max=None):
    """Per cell of the basin grid (3 x 3 over PLANE): SciPy's peak force and whether it converged."""
    peaks, converged = np.empty((3, 3)), np.empty((3, 3), dtype=bool)
    for i, theta0 in enumerate(np.linspace(*PLANE["theta0"], 3)):
        for j, thetadot0 in enumerate(np.linspace(*PLANE["thetadot0"], 3)):
            peaks[i, j], end = scipy_peak_and_end(law, (0.0, theta0, 0.0, thetadot0), u_max)
            tol = pendulum.Tolerance()
            ratio = max(
                abs(end[0]) / tol.x, abs(end[1]) / tol.theta, abs(end[2]) / tol.xdot, abs(end[3]) / tol.thetadot
            )
            assert ratio < 0.5 or ratio > 2  # far from the threshold: the verdict is robust
            converged[i, j] = ratio < 1
    return peaks, converged


@pytest.fixture(scope="module")
def unified_expected():
    return expected_cells(unified_law)


@pytest.mark.parametrize("name", ["f", "energy", "u_unified", "my_law"])
def test_a_casadi_controller_named_like_a_generated_function_gets_its_own_forces(name, unified_expected):
    controller = pendulum.CasadiController(casadi_law(name, unified_law), GAINS, gain_names=pendulum.GAIN_NAMES)
    ds = basin((3, 3), ranges=PLANE, settings=RunSettings(t_final=T_FINAL, controller=controller), progress=False)
    peaks, converged = unified_expected
    np.testing.assert_allclose(ds.peak_force.values, peaks, rtol=1e-5)
    assert (ds.success.values == converged).all()
    assert (ds.status.values[converged] == "converged").all()


def test_a_six_gain_law_named_u_unified_is_not_given_law_9s_forces():
    controller = pendulum.CasadiController(casadi_law("u_unified", other_law), GAINS, gain_names=pendulum.GAIN_NAMES)
    ds = basin((3, 3), ranges=PLANE, settings=RunSettings(t_final=T_FINAL, controller=controller), progress=False)
    peaks, converged = expected_cells(other_law)
    law_9_peaks, _ = expected_cells(unified_law)
    assert np.abs(peaks - law_9_peaks).max() > 0.1  # the two laws are told apart by their peaks
    np.testing.assert_allclose(ds.peak_force.values, peaks, rtol=1e-5)
    assert (ds.success.values == converged).all()


def test_the_emitted_law_keeps_the_fast_numpy_path_and_agrees_with_scipy(unified_expected):
    from pendulum.studies._runs import _numpy_law

    assert _numpy_law(pendulum.Unified()) is not None
    assert _numpy_law(pendulum.CasadiController(casadi_law("u_unified", unified_law), GAINS)) is None
    ds = basin((3, 3), ranges=PLANE, settings=RunSettings(t_final=T_FINAL), progress=False)
    np.testing.assert_allclose(ds.peak_force.values, unified_expected[0], rtol=1e-5)


def test_a_law_that_returns_nan_under_a_force_limit_is_non_finite_with_a_nan_peak_force():
    """Law (9) where theta < 1 rad, NaN beyond: runs that start beyond never have a force."""

    def nan_law(s, k, sin):
        return ca.if_else(s[1] > 1.0, ca.DM.nan(), unified_law(s, k, sin))

    controller = pendulum.CasadiController(casadi_law("nan_law", nan_law), GAINS, gain_names=pendulum.GAIN_NAMES)
    ranges = {"theta0": (-0.2, 2.0), "thetadot0": (-0.5, 0.5)}
    settings = RunSettings(t_final=T_FINAL, controller=controller, u_max=50.0)
    ds = basin((2, 2), ranges=ranges, settings=settings, progress=False)
    nan_row, good_row = ds.sel(theta0=2.0), ds.sel(theta0=-0.2)
    assert nan_row.status.values.tolist() == ["non-finite", "non-finite"]
    assert not nan_row.success.values.any()
    assert np.isnan(nan_row.peak_force.values).all()  # not 0.0
    for thetadot0 in ranges["thetadot0"]:
        peak, _ = scipy_peak_and_end(unified_law, (0.0, -0.2, 0.0, thetadot0), u_max=50.0)
        assert good_row.sel(thetadot0=thetadot0).peak_force.item() == pytest.approx(peak, rel=1e-5)
        assert good_row.sel(thetadot0=thetadot0).status.item() == "converged"
