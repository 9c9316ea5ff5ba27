"""``pendulum study optimal`` (issue 20, item 2): the least swing-up time over force limits x track half-lengths.

Checked against a second method (multiple shooting solves the same cell), against the inclusion of feasible
sets (a longer track or a larger force can only shorten the least time), and an executor gives what a local run
gives.
"""

import json
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from pendulum.cli import main
from pendulum.errors import InputError
from pendulum.optimal import swing_up
from pendulum.studies import RunSettings, load, optimal, plot_study, save


@pytest.fixture(scope="module")
def study():
    return optimal([20.0, 40.0], [0.5, math.inf], intervals=30, progress=False)


def test_each_cell_is_the_least_time_that_multiple_shooting_finds_too(study):
    assert study.attrs["study"] == "optimal" and study.min_time.dims == ("u_max", "x_max")
    assert study.solved.values.all()
    shooting = swing_up(u_max=20.0, x_max=0.5, intervals=60, transcription="multiple-shooting")
    assert abs(study.min_time.sel(u_max=20.0, x_max=0.5).item() - shooting.t_final) <= 0.01 * shooting.t_final
    assert (study.peak_x.sel(x_max=0.5).values <= 0.5 + 1e-6).all()


def test_more_track_or_more_force_never_lengthens_the_least_time(study):
    times = study.min_time.values
    assert (np.diff(times, axis=1) <= 1e-6 * times[:, :-1]).all(), times  # x_max ascending
    assert (np.diff(times, axis=0) <= 1e-6 * times[:-1, :]).all(), times  # u_max ascending


def test_an_executor_gives_the_local_result_and_the_figure_and_file_follow_the_registry(study, tmp_path):
    with ThreadPoolExecutor(2) as pool:  # one row: the same solves as the local study's row
        remote = optimal([40.0], [0.5, math.inf], intervals=30, progress=False, executor=pool)
    np.testing.assert_allclose(remote.min_time.values, study.min_time.sel(u_max=[40.0]).values, rtol=1e-9)
    fig = plot_study(study)
    assert fig.axes[0].get_ylabel() == "least swing-up time (s)"
    path = tmp_path / "optimal.nc"
    save(study, path)
    again = load(path)
    assert again.attrs["study"] == "optimal"
    np.testing.assert_array_equal(again.min_time.values, study.min_time.values)


def test_bad_requests_name_the_argument(capsys):
    with pytest.raises(InputError, match="needs a finite force limit"):
        optimal([math.inf], [0.5], progress=False)
    with pytest.raises(InputError, match=r"settings\.u_max: optimal sweeps the limits itself"):
        optimal([20.0], [0.5], settings=RunSettings(u_max=10.0), progress=False)
    with pytest.raises(InputError, match="intervals must be an integer"):
        optimal([20.0], [0.5], intervals=1, progress=False)
    assert main(["study", "optimal", "--controller", "energy-lqr"]) == 2
    assert "--controller: the optimal study simulates no controller" in capsys.readouterr().err
    assert main(["study", "optimal", "--u-max", "inf"]) == 2
    assert "--u-max: the least-time problem needs finite force limits" in capsys.readouterr().err


def test_the_command_prints_the_least_times(capsys):
    assert main(["study", "optimal", "--u-max", "40", "--x-max", "inf", "--intervals", "30", "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["solved"] == [[True]] and 0.5 < report["min_time"][0][0] < 1.0
