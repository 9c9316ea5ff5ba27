"""Settings that cannot give a meaningful result warn and say so in the status (issue 17, item 14).

DOPRI5 at rtol = 1 ends case 1 hundreds of metres off, and an RK4 step beyond the stability limit of
the closed loop's fast upright mode grows without bound; both used to report "ok".
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.simulation import MAX_TOLERANCE, AccuracyWarning, rk4_unstable
from tests import reference_model as ref

CASE_1 = [0.01, math.pi, 0.0, 0.0]


def reference_final(t_final: float, x0=CASE_1) -> np.ndarray:
    """Law (9) from x0 (default case 1) by SciPy's DOP853 at 1e-11 on the printed model (tests/reference_model.py)."""
    gains, params = pendulum.Unified().vector(), pendulum.Params().vector()
    sol = solve_ivp(ref.scalar_closed_loop(params, gains), (0, t_final), x0, method="DOP853", rtol=1e-11,
                    atol=1e-11)  # fmt: skip
    return sol.y[:, -1]


def test_case_1_at_rtol_1_warns_is_inaccurate_and_is_indeed_far_off():
    with pytest.warns(AccuracyWarning, match=r"rtol = 1 is above 0\.01"):
        traj = pendulum.simulate(CASE_1, 10.0, method="dopri5", rtol=1.0)
    assert traj.status == "inaccurate" and traj.warnings and "rtol" in traj.info["warnings"][0]
    assert np.abs(traj.states[-1] - reference_final(10.0)).max() > 0.1  # what the status warns about


@pytest.mark.parametrize("method", ["cvodes", "dop853", "auto"])
def test_a_loose_atol_is_inaccurate_with_every_tolerance_method(method):
    with pytest.warns(AccuracyWarning, match="atol = 0.5"):
        traj = pendulum.simulate(CASE_1, 2.0, method=method, atol=0.5, n_points=11)
    assert traj.status == "inaccurate"


def test_an_unstable_rk4_step_warns_and_is_inaccurate():
    # h = 0.05 s against the upright mode near -113 1/s (|h lambda| ~ 6 > 2.785): 4 steps from 1 mm off upright
    x0 = [0.001, 0.0, 0.0, 0.0]
    with pytest.warns(AccuracyWarning, match="beyond the stability limit"):
        traj = pendulum.simulate(x0, 0.2, method="rk4", dt=0.05, n_points=2)
    assert traj.status == "inaccurate" and "use a smaller dt" in traj.warnings[0]
    assert np.abs(traj.states[-1] - reference_final(0.2, x0)).max() > 10.0  # finite, and meaningless


def test_rk4_at_dt_20_warns_before_it_fails():
    with pytest.warns(AccuracyWarning):
        traj = pendulum.simulate(CASE_1, 40.0, method="rk4", dt=20.0, n_points=3)
    assert traj.status in ("non-finite", "diverged") and not traj.success, traj.message


def test_the_rk4_stability_limit_is_the_closed_form_on_a_real_mode_and_the_exact_region_on_a_complex_one():
    # RK4's boundary on the real axis: R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 = 1 at z = 0 and at the real root of
    # z^3/24 + z^2/6 + z/2 + 1 (-2.785)
    boundary = -min(r.real for r in np.roots([1 / 24, 1 / 6, 1 / 2, 1]) if abs(r.imag) < 1e-12)
    bad, limit, fastest = rk4_unstable(np.array([[[-100.0]]]), 0.03)
    assert bad.tolist() == [True] and limit == pytest.approx(boundary / 100, rel=1e-3) and fastest == 100.0
    # lambda = 100 i: |R(i y)|^2 = 1 - y^6/72 + y^8/576 <= 1 up to y = 2 sqrt(2), which is never a stable mode
    # but is resolved up to |h lambda| = 2.785
    rotation = np.array([[[0.0, 100.0], [-100.0, 0.0]]])
    assert (
        not rk4_unstable(rotation, 0.999 * boundary / 100)[0][0]
        and rk4_unstable(rotation, 1.001 * boundary / 100)[0][0]
    )
    # lambda = -50 +- 50i (|lambda| = 70.7): |R(h lambda)| = 1 at h lambda ~ 2.54 e^{+-3i pi/4}
    z = 2.0 * (-1 + 1j) / math.sqrt(2) * np.linspace(1.0, 1.5, 2001)
    r = np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    edge = float(np.abs(z[np.argmax(r > 1)])) / math.hypot(50, 50)  # the boundary by a scan of the closed form
    focus = np.array([[[-50.0, 50.0], [-50.0, -50.0]]])
    assert rk4_unstable(focus, 1.01 * edge)[1] == pytest.approx(edge, rel=2e-3)


def test_a_sane_default_run_is_ok_and_warns_of_nothing():
    traj = pendulum.simulate(CASE_1, 20.0)  # (filterwarnings = error: any warning fails the test)
    assert traj.status == "converged" and traj.warnings == () and "warnings" not in traj.info
    rk4 = pendulum.simulate(CASE_1, 20.0, method="rk4", rtol=None)
    assert rk4.status == "converged" and rk4.warnings == ()


def test_a_batch_at_a_loose_tolerance_or_an_unstable_step_is_inaccurate():
    x0 = [[0.01, math.pi, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]]
    with pytest.warns(AccuracyWarning, match="rtol = 0.1"):
        adaptive = pendulum.simulate_batch(x0, 5.0, method="dopri5", rtol=0.1)
    assert set(adaptive.status) <= {"inaccurate", "diverged", "non-finite"} and "inaccurate" in adaptive.status
    assert adaptive.info["warnings"] and adaptive.counts()["inaccurate"] >= 1
    with pytest.warns(AccuracyWarning, match="2 of 2 run"):
        rk4 = pendulum.simulate_batch(x0, 0.2, method="rk4", dt=0.05)
    assert "converged" not in rk4.status and "unsettled" not in rk4.status
    sane = pendulum.simulate_batch(x0, 5.0)
    assert "inaccurate" not in sane.status and "warnings" not in sane.info


def test_the_command_line_prints_the_warning_and_the_status():
    argv = ["simulate", "--case", "1", "--t-final", "5", "--method", "dopri5", "--rtol", "1", "--json"]
    out = subprocess.run([sys.executable, "-m", "pendulum", *argv], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stderr.startswith("warning: --rtol = 1 is above 0.01") and out.stderr.count("\n") == 1
    assert json.loads(out.stdout)["status"] == "inaccurate"


def test_the_sane_range_is_a_documented_constant():
    assert MAX_TOLERANCE == 1e-2
