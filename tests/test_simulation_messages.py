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
    # theta0 = -2.414: the cart runs away (tests/test_batch.py), and auto needs more than 100000 steps
    out = pendulum_cli("simulate", "--x0=0.01,-2.414,0,0", "--t-final", "10")
    assert out.returncode == 1 and "max_steps = 100000 steps were not enough" in out.stderr
    assert "--rtol" in out.stderr and "--t-final" in out.stderr and "raise max_steps" not in out.stderr


def test_the_api_suggests_max_steps_when_max_steps_run_out():
    with pytest.raises(pendulum.SimulationError, match="raise max_steps"):
        pendulum.simulate(CASE_1, 10.0, method="dop853", max_steps=10)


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
    assert traj.method == "cvodes" and traj.status == "ok"
    with pytest.raises(CompilerError, match="No space left on device"):  # asked for explicitly: no fallback
        pendulum.simulate(CASE_1, 1.0, n_points=11, method="auto")


def test_the_help_no_longer_says_x_max_is_not_for_cvodes(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    assert "not cvodes" not in capsys.readouterr().out


def test_swing_up_time_is_not_claimed_from_the_last_of_two_output_times():
    coarse = pendulum.simulate(CASE_1, 20.0, n_points=2)
    assert math.isnan(coarse.metrics().swing_up_time)  # it used to be t_final
    fine = pendulum.simulate(CASE_1, 20.0)
    assert 1.0 < fine.metrics().swing_up_time < 2.0  # the paper's Fig. 2: up in about 1.2 s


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
