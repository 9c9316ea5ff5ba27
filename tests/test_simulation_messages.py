"""Messages and checks of simulate / simulate_batch and their commands (issue 17, the Low items)."""

import math
import subprocess
import sys

import numpy as np
import pytest

import pendulum
from pendulum.cli import main
from pendulum.simulation import MAX_ANGLE, MAX_STEPS, CompilerError

CASE_1 = [0.01, math.pi, 0.0, 0.0]


def pendulum_cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pendulum", *argv], capture_output=True, text=True)


def test_the_command_line_suggests_its_own_options_when_max_steps_run_out():
    out = pendulum_cli("simulate", "--method", "dop853", "--max-steps", "10", "--t-final", "10")
    assert out.returncode == 1 and "used its --max-steps = 10 steps" in out.stderr, out.stderr
    assert "--rtol" in out.stderr and "--t-final" in out.stderr and "raise max_steps" not in out.stderr
    assert out.stderr.count("\n") == 1 and "status: failed: " in out.stdout


def test_a_run_that_diverges_is_an_outcome_of_the_law_not_an_error_of_the_command():
    # theta0 = -2.414: the cart runs away (tests/test_batch.py); the run stops at the runaway bound
    out = pendulum_cli("simulate", "--x0=0.01,-2.414,0,0", "--t-final", "10", "--json")
    assert out.returncode == 0, out.stderr
    assert '"status": "diverged"' in out.stdout and "beyond the runaway bound 100" in out.stdout


def test_the_api_suggests_max_steps_when_max_steps_run_out_for_accuracy():
    traj = pendulum.simulate(CASE_1, 10.0, method="dop853", max_steps=10)
    assert traj.status == "failed" and not traj.success
    assert "used its max_steps = 10 steps" in traj.message and "raise max_steps" in traj.message, traj.message


def test_a_stiff_run_out_of_steps_is_told_to_use_an_implicit_method():
    # Upright, the closed loop's fast mode (-113 1/s with the paper's gains; much faster with these) holds an
    # explicit method's step at its stability limit: DOPRI5 spends its steps there, BDF does not.
    stiff = pendulum.Unified(k1=20.0, k2=2000.0, k3=40.0, k4=400.0)
    traj = pendulum.simulate([0.0, 0.05, 0, 0], 20.0, controller=stiff, method="dopri5", max_steps=2000)
    assert traj.status == "failed" and "stiff" in traj.message and "method='auto'" in traj.message, traj.message
    assert pendulum.simulate([0.0, 0.05, 0, 0], 20.0, controller=stiff, method="bdf", max_steps=2000).success


def test_a_run_that_blows_up_before_the_runaway_bound_is_told_more_steps_will_not_help():
    # With no runaway bound, the LQR from hanging spins ever faster until the steps run out.
    lqr = pendulum.LinearFeedback(pendulum.EnergyLQR().K)
    no_bound = pendulum.Tolerance(runaway=math.inf)
    traj = pendulum.simulate(CASE_1, 8.0, controller=lqr, tolerance=no_bound, max_steps=20_000)
    assert traj.status in ("failed", "non-finite"), traj.message
    if traj.status == "failed":
        assert "blowing up" in traj.message and "more steps will not help" in traj.message, traj.message


def test_the_lqr_from_hanging_says_diverged_single_and_batch_alike():
    lqr = pendulum.LinearFeedback(pendulum.EnergyLQR().K)
    for t_final in (5.0, 8.0):
        single = pendulum.simulate(CASE_1, t_final, controller=lqr)
        batch = pendulum.simulate_batch(CASE_1, t_final, controller=lqr)
        assert single.status == batch.status[0] == "diverged", (single.message, batch.message(0))
        assert single.message == batch.message(0) and single.t[-1] < 1.0
        assert max(abs(single.x[-1]), abs(single.xdot[-1])) > 100.0


@pytest.mark.parametrize("function", [pendulum.simulate, pendulum.simulate_batch])
@pytest.mark.parametrize("max_steps", [2**63, MAX_STEPS + 1, 0])
def test_max_steps_is_bounded_with_an_error_that_names_it(function, max_steps):
    with pytest.raises(ValueError, match=r"max_steps must be a positive integer at most 1e\+09"):
        function(CASE_1, 1.0, method="dop853", max_steps=max_steps)


@pytest.mark.parametrize("function", [pendulum.simulate, pendulum.simulate_batch])
def test_the_initial_angle_has_one_bound_for_single_runs_and_batches(function):
    with pytest.raises(ValueError, match=r"x0: theta = 1e\+07 rad is beyond 1e\+06 rad"):
        function([0.0, 1e7, 0.0, 0.0], 1.0)
    assert function([0.0, MAX_ANGLE, 0.0, 0.0], 0.01) is not None


def test_the_default_method_falls_back_to_cvodes_when_the_compile_fails(monkeypatch):
    from pendulum.simulation import _adaptive

    def no_space(loop, compiler):
        raise CompilerError("cannot write compiled code to /cache (No space left on device)")

    monkeypatch.setattr(_adaptive, "_library", no_space)
    with pytest.warns(RuntimeWarning, match=r"No space left on device.*method='cvodes' instead"):
        traj = pendulum.simulate(CASE_1, 1.0, n_points=11)
    assert traj.method == "cvodes" and traj.success
    with pytest.raises(CompilerError, match="No space left on device"):  # asked for explicitly: no fallback
        pendulum.simulate(CASE_1, 1.0, n_points=11, method="auto")


def test_the_help_no_longer_says_x_max_is_not_for_cvodes(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    assert "not cvodes" not in capsys.readouterr().out


def test_swing_up_time_is_not_claimed_from_the_last_of_two_output_times():
    # On the output grid (CVODES), two output times cannot tell when the pendulum swung up
    coarse = pendulum.simulate(CASE_1, 20.0, n_points=2, method="cvodes")
    assert math.isnan(coarse.metrics().swing_up_time)  # it used to be t_final
    fine = pendulum.simulate(CASE_1, 20.0, method="cvodes")
    assert 1.0 < fine.metrics().swing_up_time < 2.0  # the paper's Fig. 2: up in about 1.2 s
    # from the steps of an adaptive run, two output times are enough
    assert 1.0 < pendulum.simulate(CASE_1, 20.0, n_points=2).metrics().swing_up_time < 2.0


@pytest.mark.parametrize("text", ["inf", "none", "INF"])
def test_u_max_inf_or_none_means_no_limit_for_simulate(text, capsys):
    assert main(["simulate", "--case", "1", "--t-final", "1", "--n-points", "11", "--u-max", text, "--json"]) == 0
    assert '"u_max": null' in capsys.readouterr().out


def test_u_max_inf_means_no_limit_for_compare_as_for_study(capsys):
    assert main(["compare", "--case", "1", "--t-final", "0.2", "--u-max", "inf", "--json"]) == 0
    assert '"u_max": null' in capsys.readouterr().out


@pytest.mark.parametrize("text", ["0", "-1", "nan", "ten"])
def test_a_bad_u_max_is_a_one_line_usage_error_naming_the_option(text, capsys):
    assert main(["simulate", "--case", "1", "--t-final", "1", f"--u-max={text}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --u-max must be a positive") and err.count("\n") == 1


def test_n_points_messages_name_the_option_the_user_typed(capsys):
    assert main(["simulate", "--case", "1", "--n-points", "1"]) == 2
    assert "--n-points must be an integer >= 2" in capsys.readouterr().err
    assert main(["simulate", "--case", "1", "--n-points", "20000000"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --n-points: ") and "(640 MB)" in err and "(400 MB)" in err


def test_a_batch_force_of_a_failed_law_is_nan_not_zero():
    import casadi as ca

    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    law = pendulum.CasadiController(
        ca.Function("nan_everywhere", [state, gains, params], [math.nan + 0 * gains[0]]), [1.0]
    )
    result = pendulum.simulate_batch([[0.0, 0.1, 0, 0]], 1.0, controller=law, u_max=10.0, n_points=3)
    assert result.status.tolist() == ["non-finite"] and np.isnan(result.u).all()
