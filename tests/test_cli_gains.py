"""``pendulum gains search``: table and JSON against the API; errors are one line, exit 2."""

import json
import subprocess
import sys

import numpy as np
import pytest

import pendulum
from pendulum import Params
from pendulum.cli import main


def test_json_lists_admissible_gains_that_the_eigenvalues_confirm(capsys):
    assert main(["gains", "search", "-n", "1500", "--seed", "4", "--top", "0", "--json", "--params", "M=2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_sampled"] == 1500 and out["n_admissible"] == len(out["gains"]) > 0
    rows = np.array([[g[k] for k in pendulum.GAIN_NAMES] for g in out["gains"]])
    params = Params(M=2)
    assert np.all(pendulum.eigenvalues("up", params=params, gains=rows).real.max(axis=1) < 0)
    assert np.all(pendulum.eigenvalues("down", params=params, gains=rows).real.max(axis=1) > 0)


def test_table_ranked_by_decay_rate_prints_the_best_first(capsys):
    assert (
        main(
            [
                "gains",
                "search",
                "-n",
                "800",
                "--seed",
                "1",
                "--rank-by",
                "decay_rate",
                "--top",
                "3",
                "--ranges",
                "k2=50:300,k4=10:100",
                "--fix",
                "k1=2,k3=6",
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    assert lines[1] == "box: k2 in [50, 300], k4 in [10, 100]"
    assert "ranked by decay_rate, best first" in lines[2]
    decay = [float(line.split()[6]) for line in lines[4:7]]
    assert decay == sorted(decay, reverse=True) and len(lines) == 7


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--ranges", "k1=0-20"], "--ranges: expected name=low:high"),
        (["--ranges", "k1=a:2"], "needs two numbers"),
        (["--ranges", "k1=3:2"], "finite low <= high"),
        (["--fix", "k1=2"], "--fix: k1 also in --ranges"),
        (["-n", "0"], "-n/--samples must be positive"),
        (["--params", "m=0"], "Params.m must be positive"),
        (["--rank-by", "beauty"], "invalid choice"),
        (["--u-max", "50"], "--u-max acts on the simulated swing-up"),
        (["--u-max", "-1", "--rank-by", "peak_force"], "--u-max must be a positive finite force in N"),
        (["--x-max", "0", "--rank-by", "peak_force"], "--x-max must be a positive finite track half-length in m"),
        (["--x-max", "1"], "--x-max acts on the simulated swing-up"),
        (["--t-final", "0", "--rank-by", "peak_force"], "--t-final must be a positive number"),
    ],
)
def test_bad_options_give_one_line_and_exit_status_2(capsys, argv, message):
    assert main(["gains", "search", "-n", "10", *argv]) == 2
    captured = capsys.readouterr()
    assert message in captured.err and captured.err.count("\n") == 1 and captured.out == ""


def test_real_process_reports_a_bad_range_without_traceback():
    done = subprocess.run(
        [sys.executable, "-m", "pendulum", "gains", "search", "--ranges", "k1="],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip() == "error: --ranges: expected name=low:high, got 'k1='"


def test_a_search_under_a_force_limit_reports_which_gains_swing_up_within_it(capsys):
    argv = ["gains", "search", "-n", "40", "--seed", "5", "--rank-by", "peak_force", "--u-max", "40", "--t-final", "8"]
    assert main([*argv, "--json", "--top", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["u_max"] == 40.0 and 0 <= out["n_swing_up"] <= out["n_admissible"]
    scores = [row["score"] for row in out["gains"] if row["score"] is not None]
    assert len(scores) == out["n_swing_up"] and all(s <= 40.0 + 1e-9 for s in scores)  # clipped: |u| <= u_max
