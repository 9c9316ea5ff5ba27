"""``pendulum study``: the JSON summary equals the library's Dataset, a saved study redraws, one-line errors."""

import json

import numpy as np
import pytest

from pendulum.cli import main
from pendulum.studies import RunSettings, basin, load

PNG = b"\x89PNG\r\n\x1a\n"


def test_study_basin_json_quiet_reports_the_library_numbers_and_throughput(capsys):
    assert main(["study", "basin", "--grid", "5x5", "--t-final", "5", "--json", "--quiet"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert captured.err == ""
    expected = basin((5, 5), settings=RunSettings(t_final=5.0), progress=False)
    assert report["runs"] == 25 and report["grid"] == [5, 5]
    assert report["success_rate"] == expected.attrs["success_rate"]
    assert report["counts"] == json.loads(expected.attrs["counts"])
    assert report["runs_per_second"] > 0


def test_study_plot_redraws_a_saved_study_as_png(tmp_path, capsys):
    saved, figure = tmp_path / "basin.nc", tmp_path / "basin.png"
    assert main(["study", "basin", "--grid", "4x3", "--t-final", "3", "--quiet", "--save", str(saved)]) == 0
    assert "runs/s" in capsys.readouterr().out
    assert load(saved).success.shape == (4, 3)
    assert main(["study", "plot", str(saved), "-o", str(figure)]) == 0
    assert figure.read_bytes()[:8] == PNG


def test_study_limits_and_robustness_run_from_the_command_line(tmp_path, capsys):
    assert main(["study", "limits", "--u-max", "5,500", "--x-max", "inf", "--basin-grid", "2x2",
                 "--t-final", "20", "--optimal-horizon", "none", "--json", "--quiet"]) == 0  # fmt: skip
    report = json.loads(capsys.readouterr().out)
    assert report["hanging_success"] == [[False], [True]]
    zarr = tmp_path / "rob.zarr"
    assert main(["study", "robustness", "--grid", "2", "--vary", "M,l", "--t-final", "2", "--quiet",
                 "--save", str(zarr), "--json"]) == 0  # fmt: skip
    report = json.loads(capsys.readouterr().out)
    assert report["admissible_rate"] == float(np.mean(load(zarr).admissible))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["study", "basin", "--grid", "0x5"], "--grid: grid sizes must be positive"),
        (["study", "basin", "--grid", "5y5"], "--grid: expected NxN"),
        (["study", "basin", "--grid", "3000x3000"], "limit"),
        (["study", "basin", "--plane", "theta,x0"], "unknown coordinate 'theta'"),
        (["study", "basin", "--x-max", "-1"], "--x-max must be a positive finite track half-length in m, got -1.0"),
        (["study", "basin", "--u-max", "abc"], "--u-max is not a number, got 'abc'"),
        (["study", "basin-monte-carlo", "-n", "-3"], "--samples must be a positive number of samples, got -3"),
        (["study", "basin-monte-carlo", "--seed", "-1"], "--seed must be a non-negative integer"),
        (["study", "basin", "--monte-carlo", "5"], "unrecognized arguments: --monte-carlo 5"),
        (["study", "robustness-monte-carlo", "--spread", "2"], "--spread must be a fraction in [0, 1)"),
        (["study", "limits", "--u-max", "10,10"], "--u-max: a value is given twice"),
        (["study", "limits", "--basin-grid", "3000x3000"], "--basin-grid: 9,000,000 runs is more than the limit"),
        (["study", "robustness", "--vary", "M,q"], "unknown parameter 'q'"),
        (["study", "robustness", "--grid", "3x3"], "--grid: expected 3 sizes"),
        (["study", "basin", "--save", "out.csv"], "extension must be .nc"),
        (["study", "basin", "--workers", "0"], "--workers must be from 1"),
        (["study", "plot", "missing.nc", "-o", "x.png"], "no such study file"),
    ],
)
def test_bad_values_exit_2_with_one_line_naming_the_problem(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
