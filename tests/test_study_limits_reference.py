"""The optimal reference of ``pendulum study limits`` (issue 20, item 2): the least open-loop force that swings
up on each track within a horizon, beside the controller's least force limit of the grid.

Checked against what is independent of the reference's own solves: the least-time swing-up at 20 N on
+-0.5 m (another problem, another objective) ends at rest upright in about 1.05 s and stays there with no
force, so 20 N is feasible within the horizon and bounds the least force from above; CVODES re-integrates a
least-force input to upright; and law (9)'s least force limit of the grid is where its runs say it is.
"""

import json
import math

import numpy as np
import pytest

import pendulum
from pendulum.cli import main
from pendulum.errors import InputError
from pendulum.optimal import swing_up
from pendulum.studies import RunSettings, limits, load, plot_study, save

HORIZON, INTERVALS = 3.0, 60


@pytest.fixture(scope="module")
def study():
    return limits([20.0, 500.0], [0.5, math.inf], shape=1, optimal_horizon=HORIZON, optimal_intervals=INTERVALS,
                  settings=RunSettings(t_final=10.0), progress=False)  # fmt: skip


def test_the_least_open_loop_force_is_below_a_force_known_to_suffice_and_never_grows_with_the_track(study):
    assert study.optimal_solved.values.all()
    force = study.optimal_least_force
    least_time = swing_up(u_max=20.0, x_max=0.5, intervals=60)
    assert least_time.t_final < HORIZON  # then at rest upright, u = 0: 20 N suffices within the horizon
    assert 0.0 < force.sel(x_max=0.5).item() <= 20.0 + 1e-6
    assert force.sel(x_max=math.inf).item() <= force.sel(x_max=0.5).item() + 1e-9
    assert study.attrs["optimal_horizon"] == HORIZON and study.attrs["optimal_intervals"] == INTERVALS


def test_the_least_force_input_reaches_upright_when_cvodes_integrates_it(study):
    best = swing_up(objective="force", u_max=1e4, x_max=0.5, t_final=HORIZON, intervals=INTERVALS,
                    start=study.attrs["x0"])  # fmt: skip
    assert best.value >= study.optimal_least_force.sel(x_max=0.5).item() - 1e-9  # the study keeps the least
    check = best.verify()
    assert check["max_state_deviation"] <= 1e-3 and check["max_track_violation"] <= 1e-3, check
    assert np.abs(best.inputs).max() <= best.value + 1e-6


def test_the_controllers_least_force_limit_is_the_least_of_the_grid_that_swung_up(study):
    success = study.hanging_success.values
    for j, x_max in enumerate(study.x_max.values):
        expected = study.u_max.values[success[:, j]].min() if success[:, j].any() else math.nan
        assert np.array_equal(study.least_force.sel(x_max=x_max).item(), expected, equal_nan=True)
    # a single run says the same: clipped at 20 N, law (9) swings up, but over more than 0.5 m of track
    run = pendulum.simulate(study.attrs["x0"], 10.0, u_max=20.0)
    assert run.status == "converged" and np.abs(run.x).max() > 0.5
    assert math.isnan(study.least_force.sel(x_max=0.5).item())
    assert study.least_force.sel(x_max=math.inf).item() == 20.0


def test_the_reference_survives_a_file_and_draws_its_lines(study, tmp_path):
    path = tmp_path / "limits.nc"
    save(study, path)
    again = load(path)
    np.testing.assert_array_equal(again.optimal_least_force.values, study.optimal_least_force.values)
    fig = plot_study(again)
    dashed = [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == 2 and "least open-loop force in 3 s" in fig.axes[0].get_ylabel()


def test_bad_reference_options_name_the_option(capsys):
    with pytest.raises(InputError, match="optimal_horizon must be a positive finite number of s"):
        limits([20.0], [0.5], shape=1, optimal_horizon=-1.0, progress=False)
    with pytest.raises(InputError, match="optimal_intervals is given without an optimal_horizon"):
        limits([20.0], [0.5], shape=1, optimal_horizon=None, optimal_intervals=10, progress=False)
    with pytest.raises(InputError, match="optimal_intervals must be an integer from 2 to 5000"):
        limits([20.0], [0.5], shape=1, optimal_intervals=1, progress=False)
    assert main(["study", "limits", "--optimal-horizon", "soon"]) == 2
    assert "--optimal-horizon must be a positive number of seconds or none, got 'soon'" in capsys.readouterr().err


def test_the_command_prints_both_least_forces(capsys):
    argv = ["study", "limits", "--u-max", "500", "--x-max", "inf", "--basin-grid", "1x1", "--t-final", "10",
            "--optimal-horizon", "2", "--json", "--quiet"]  # fmt: skip
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["least_force"] == [500.0] and report["optimal_horizon"] == 2.0
    assert 0.0 < report["optimal_least_force"][0] < 500.0
