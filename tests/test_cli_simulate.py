"""``pendulum simulate``: the paper's cases, arbitrary runs, JSON, figures, and one-line errors."""

import json
import math
import subprocess
import sys

import pytest

from pendulum.cli import main


def test_case_2_json_reports_the_command_and_metrics(capsys):
    assert main(["simulate", "--case", "2", "--json", "--t-final", "20"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["gains"]["x_ref"] == 3.0 and report["case"] == 2
    assert report["final_state"]["x"] == pytest.approx(3.0, abs=0.05)
    assert report["metrics"]["swing_up_time"] < 2.0
    assert set(report["metrics"]) >= {"overshoot", "settling_time_x", "oscillations", "peak_u", "final_error"}


def test_plot_writes_a_png_with_the_four_panels(tmp_path, capsys):
    target = tmp_path / "fig2.png"
    assert main(["simulate", "--case", "1", "--t-final", "10", "--plot", str(target)]) == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = capsys.readouterr().out
    assert "swing_up_time" in out and f"figure written to {target}" in out


def test_arbitrary_run_from_options_matches_the_library(capsys):
    import pendulum

    argv = [
        "simulate",
        "--x0=-0.5,0.4,0,0",
        "--t-final",
        "3",
        "--k2",
        "120",
        "--x-ref",
        "1",
        "--params",
        "M=2,l=0.4",
        "--json",
        "--n-points",
        "31",
    ]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    traj = pendulum.simulate(
        [-0.5, 0.4, 0, 0],
        3.0,
        controller=pendulum.Unified(k2=120, x_ref=1.0),
        params=pendulum.Params(M=2, l=0.4),
        n_points=31,
    )
    assert report["final_state"]["x"] == pytest.approx(traj.states[-1, 0], abs=1e-12)
    assert report["params"]["M"] == 2.0 and report["gains"]["k2"] == 120.0


def test_rk4_method_and_text_table(capsys):
    assert main(["simulate", "--t-final", "2", "--method", "rk4", "--dt", "2e-3"]) == 0
    out = capsys.readouterr().out
    assert "rk4" in out and "peak_u" in out and " N" in out


@pytest.mark.parametrize(
    ("argv", "message", "status"),
    [
        (["simulate", "--x0", "1,2,3"], "--x0: expected 4 comma-separated numbers", 2),
        (["simulate", "--x0", "1,2,3,zz"], "--x0: thetadot='zz' is not a number", 2),
        (["simulate", "--x0", "1,nan,0,0"], "--x0: theta='nan' is not finite", 2),
        (["simulate", "--t-final", "-1"], "--t-final must be a positive number", 2),
        (["simulate", "--t-final", "0"], "--t-final must be a positive number", 2),
        (["simulate", "--method", "rk4", "--dt", "0"], "dt must be positive", 2),
        (["simulate", "--n-points", "1"], "--n-points must be an integer >= 2", 2),
        (["simulate", "--case", "3"], "invalid choice", 2),
        (["simulate", "--params", "l=-1"], "Params.l must be positive", 2),
        (["simulate", "--k2", "abc"], "invalid float value", 2),
        (
            ["simulate", "--plot", "/nonexistent-dir/fig.png", "--t-final", "1"],
            "--plot: the directory '/nonexistent-dir' does not exist",
            2,
        ),
        (["simulate", "--method", "dop853", "--max-steps", "10"], "failed: dop853 used its --max-steps = 10", 1),
        (["simulate", "--c", "-100", "--t-final", "5", "--method", "rk4"], "non-finite: ", 1),
    ],
)
def test_bad_runs_give_one_line_and_the_right_exit_status(capsys, argv, message, status):
    assert main(argv) == status
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_installed_command_prints_no_traceback_on_failure():
    result = subprocess.run(
        [sys.executable, "-m", "pendulum", "simulate", "--x0", "1,2"], capture_output=True, text=True
    )
    assert result.returncode == 2 and result.stderr.startswith("error: --x0") and "Traceback" not in result.stderr


def test_case_option_values_can_be_overridden(capsys):
    assert main(["simulate", "--case", "2", "--x-ref", "1.5", "--t-final", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["gains"]["x_ref"] == 1.5 and report["x0"][1] == pytest.approx(math.pi)
