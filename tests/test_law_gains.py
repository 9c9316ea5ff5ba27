"""Law (9)'s best gains under limits (``pendulum.optimal._law_gains.best_law_gains``), checked independently.

Every check of a found answer is against something the solver did not compute: a SciPy ``solve_ivp`` run of the
hand-written model of tests/reference_model.py, the eigenvalues of that model's closed-loop Jacobian at upright,
and law (9) re-evaluated by the same model at the transcription's nodes.  The solves are shared (one per
objective, module-scoped) to keep the file near 30 s.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError
from pendulum.optimal import best_law_gains
from tests import reference_model as ref

START = np.array([0.01, math.pi, 0.0, 0.0])  # Section IV's start: 0.01 m off hanging at rest
PARAMS = pendulum.Params().vector()
DECAY = 0.05  # best_law_gains' default least decay rate at upright, 1/s
FAST = {"n_random": 0, "intervals": 100, "settle_intervals": 20}  # one start (the paper's gains), a coarser mesh


@pytest.fixture(scope="module")
def least_force():
    """The least force on a +-2 m track (the repository's random search found no gains under 50 N there)."""
    return best_law_gains(objective="force", x_max=2.0, **FAST)


@pytest.fixture(scope="module")
def least_track():
    return best_law_gains(objective="track", u_max=120.0, **FAST)


def _reference_run(best, t_final=60.0):
    """The gains closed loop, unclipped, by SciPy's DOP853 on tests/reference_model.py, densely sampled."""
    gains = [*best.controller.vector()[:5], 0.0]
    run = solve_ivp(
        ref.scalar_closed_loop(PARAMS, gains), (0.0, t_final), START, method="DOP853", rtol=1e-10, atol=1e-10,
        dense_output=True,
    )  # fmt: skip
    assert run.success, run.message
    t = np.linspace(0.0, t_final, 120_001)
    states = run.sol(t).T
    return states, ref.unified_force(states, gains)


@pytest.mark.parametrize("which", ["least_force", "least_track"])
def test_found_gains_swing_up_from_hanging_in_scipy_on_the_reference_model_within_both_limits(which, request):
    best = request.getfixturevalue(which)
    states, force = _reference_run(best)
    x, theta, xdot, thetadot = states[-1]
    wrapped = (theta + math.pi) % (2 * math.pi) - math.pi
    # at rest upright after 60 s (the decay rate at upright is at least 0.05 /s, from within 0.05 of it)
    assert abs(x) < 0.05 and abs(wrapped) < 0.01 and abs(xdot) < 0.05 and abs(thetadot) < 0.05
    assert np.cos(states[:, 1]).max() > 0.99  # and it got there by swinging up, not by staying below
    assert np.abs(force).max() <= best.u_max * 1.01  # the law itself, never clipped, stays within the limit
    assert np.abs(states[:, 0]).max() <= best.x_max * 1.01
    if best.objective == "force":
        assert best.x_max == 2.0 and np.abs(states[:, 0]).max() <= 2.0
    else:
        assert best.u_max == 120.0 and np.abs(force).max() <= 120.0


@pytest.mark.parametrize("which", ["least_force", "least_track"])
def test_found_gains_are_admissible_by_the_eigenvalues_of_the_reference_closed_loop_jacobian(which, request):
    gains = [*request.getfixturevalue(which).controller.vector()[:5], 0.0]
    up = np.linalg.eigvals(ref.closed_loop_jacobian(np.zeros(4), gains, PARAMS))
    down = np.linalg.eigvals(ref.closed_loop_jacobian(np.array([0.0, math.pi, 0.0, 0.0]), gains, PARAMS))
    assert up.real.max() <= -DECAY * (1 - 1e-6)  # stable at upright, with the decay margin imposed
    assert down.real.max() > 0  # and hanging is unstable, so the swing-up can start


@pytest.mark.parametrize("which", ["least_force", "least_track"])
def test_the_transcription_satisfies_its_constraints_to_1e_6(which, request):
    best = request.getfixturevalue(which)
    assert best.report["success"] and best.report["max_violation"] < 1e-6
    gains = [*best.controller.vector()[:5], 0.0]
    force = ref.unified_force(best.states, gains)  # law (9) at the nodes, by the hand-written model
    assert np.abs(best.states[0] - START).max() < 1e-6
    assert np.abs(force).max() <= best.u_max * (1 + 1e-6)
    assert np.abs(best.states[:, 0]).max() <= best.x_max * (1 + 1e-6)
    x, theta, xdot, thetadot = best.states[-1]
    assert max(abs(x), abs(xdot), abs(thetadot)) <= 0.05 + 1e-6 and math.cos(theta) >= math.cos(0.05) - 1e-6
    assert np.all(np.diff(best.times) > 0) and best.times[-1] == pytest.approx(best.t_final)


def test_the_least_force_on_a_2_m_track_is_below_what_the_paper_gains_and_the_random_search_need(least_force):
    # the paper's gains need 443 N and 2.08 m of track; the documented random search found nothing under 50 N
    assert least_force.value < 443.0
    assert least_force.verification["ok"] and least_force.verification["status"] == "converged"


def test_the_least_force_is_no_less_than_the_open_loop_least_force_over_the_same_horizon(least_force):
    # law (9)'s run is one open-loop input; the open-loop optimum at the same horizon and track can only be lower
    # (it ends exactly at upright, law (9) within 0.05 of it: compared with a 5 % allowance)
    open_loop = pendulum.optimal.swing_up(
        objective="force", x_max=2.0, t_final=least_force.t_final, u_max=500.0, intervals=40
    )
    assert open_loop.value <= least_force.verification["peak_u"] * 1.05


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"objective": "time", "x_max": 1.0}, "objective"),
        ({"objective": "force"}, "x_max"),
        ({"objective": "track"}, "u_max"),
        ({"objective": "force", "x_max": -1.0}, "x_max"),
        ({"objective": "track", "u_max": 0.0}, "u_max"),
        ({"objective": "force", "x_max": 1.0, "transcription": "euler"}, "transcription"),
        ({"objective": "force", "x_max": 1.0, "intervals": 1}, "intervals"),
        ({"objective": "force", "x_max": 1.0, "decay": -0.1}, "decay"),
        ({"objective": "force", "x_max": 1.0, "start": [0.0, math.pi]}, "start"),
        ({"objective": "force", "x_max": 1.0, "starts": [[-2.0, 140.0, 6.0, 60.0, 3.0]]}, "starts[0]"),
    ],
)
def test_bad_requests_are_input_errors_naming_the_argument(kwargs, named):
    with pytest.raises(InputError, match=named.replace("[", r"\[").replace("]", r"\]")):
        best_law_gains(**kwargs)


def test_the_command_line_passes_its_options_and_prints_the_gains_and_their_verification(
    least_force, capsys, monkeypatch
):
    import pendulum.optimal
    from pendulum.cli import main

    asked = {}

    def solved(**kwargs):  # the module's shared solve, instead of a second one of the same problem
        asked.update(kwargs)
        return least_force

    monkeypatch.setattr(pendulum.optimal, "best_law_gains", solved)  # where the command takes it from
    argv = ["optimize", "gains", "--objective", "force", "--x-max", "2", "--n-random", "0", "--intervals", "100",
            "--settle-intervals", "20"]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert asked["x_max"] == 2.0 and asked["objective"] == "force" and asked["intervals"] == 100
    assert asked["u_max"] is None and asked["n_random"] == 0 and asked["settle_intervals"] == 20
    assert report["gains"] == pytest.approx(least_force.gains)
    assert report["ipopt"]["success"] and report["verification"]["ok"] and report["starts"][0]["name"] == "paper"
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert (
        "least force on |x| <= 2 m" in text and "k2 = " in text and "verification (30 s simulation): converged" in text
    )


def test_the_command_line_names_the_missing_or_bad_option(capsys):
    from pendulum.cli import main

    assert main(["optimize", "gains", "--objective", "track"]) == 2
    assert "--u-max" in capsys.readouterr().err
    assert main(["optimize", "gains", "--x-max", "-1"]) == 2
    assert "--x-max" in capsys.readouterr().err
    assert main(["optimize", "gains", "--objective", "energy", "--x-max", "1"]) == 2
    assert "--objective" in capsys.readouterr().err
