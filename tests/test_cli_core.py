"""The command line frame: one-line errors, exit status 2 for usage errors, the equilibria command."""

import json
import subprocess
import sys

import pytest

from pendulum.cli import main


def test_equilibria_reports_up_stable_and_down_unstable_for_the_papers_design(capsys):
    assert main(["equilibria", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["equilibria"]["up"]["stable"] is True
    assert report["equilibria"]["down"]["stable"] is False
    assert report["params"]["J"] == pytest.approx(0.03)


def test_equilibria_text_names_both_verdicts(capsys):
    assert main(["equilibria", "--gains", "k2=140,k4=60"]) == 0
    out = capsys.readouterr().out
    assert "up equilibrium (theta = 0): locally asymptotically stable" in out
    assert "down equilibrium (theta = pi): unstable" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["equilibria", "--gains", "k9=1"], "unknown name 'k9'"),
        (["equilibria", "--params", "l=abc"], "l='abc' is not a number"),
        (["equilibria", "--params", "l"], "expected name=value"),
        (["equilibria", "--params", "l=-1"], "Params.l must be positive"),
        (["equilibria", "--params", "M=nan"], "is not finite"),
        (["equilibria", "--bogus"], "unrecognized arguments: --bogus"),
        (["no-such-command"], "invalid choice"),
        ([], "required"),
    ],
)
def test_bad_command_lines_give_one_line_and_exit_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_installed_console_script_fails_cleanly_without_a_traceback():
    result = subprocess.run(
        [sys.executable, "-m", "pendulum", "equilibria", "--params", "g=0"], capture_output=True, text=True
    )
    assert result.returncode == 2
    assert result.stderr.strip() == "error: Params.g must be positive, got 0.0"
    assert "Traceback" not in result.stderr
