"""``pendulum compare`` under limits (issue 20, item 5) and for every plant (issue 19, item 6).

The command's numbers are checked against runs made here through the library (``pendulum.simulate`` of a
controller built here, the energy integrated by this file's own trapezoid), and the limits against the runs'
own force and cart position.  The comparison under limits is computed once for this module (a 2 s horizon:
the swing-ups take ~0.7 s), and the table and the JSON are printed from it.
"""

import contextlib
import io
import json
import math
from functools import cache

import numpy as np
import pytest

import pendulum
from pendulum.cli import main
from pendulum.commands._runs import model_errors
from pendulum.optimal import TrajectoryLQR, swing_up
from pendulum.optimal._mpc import MPC

U_MAX, X_MAX, T_FINAL = 20.0, 0.5, 2.0
START = [0.01, math.pi, 0.0, 0.0]  # case 1's
LIMITS = ["compare", "--u-max", "20", "--x-max", "0.5", "--t-final", "2"]
LABELS = {"unified": "law (9)", "energy_lqr": "energy-LQR", "trajectory_lqr": "trajectory LQR", "mpc": "NMPC"}
SAMPLE_TIMES = {"trajectory_lqr": 0.002, "mpc": 0.02}
PLANTS = {"nominal": pendulum.Params(), "m x 1.2": pendulum.Params(m=1.2), "l x 1.2": pendulum.Params(l=0.36)}


def printed(argv: list[str]) -> str:
    """What ``pendulum ARGV`` prints (it must succeed)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    return out.getvalue()


@pytest.fixture(scope="module")
def limits_once():
    """The command's runs under limits, made once for the module whatever it prints."""
    import pendulum.commands.compare as command

    real, made = command.compare_under_limits, {}

    def once(**options):
        key = repr(sorted(options.items()))
        if key not in made:
            made[key] = real(**options)
        return made[key]

    patch = pytest.MonkeyPatch()
    patch.setattr(command, "compare_under_limits", once)
    yield made
    patch.undo()


@pytest.fixture(scope="module")
def report(limits_once):
    return json.loads(printed([*LIMITS, "--json"]))


@cache
def controller(name: str):
    """Each controller as the command documents it, built here on the nominal model."""
    if name == "unified":
        return pendulum.Unified()
    if name == "energy_lqr":
        return pendulum.EnergyLQR()
    if name == "trajectory_lqr":
        plan = swing_up(u_max=0.9 * U_MAX, x_max=0.8 * X_MAX, start=START, intervals=60)
        return TrajectoryLQR(plan, Q=[100.0, 100.0, 1.0, 1.0], R=0.1)
    return None  # the NMPC keeps its plan from sample to sample: a new one for every run


@cache
def direct(plant: str, name: str):
    """The run of controller ``name`` on plant ``plant``, made here through the library."""
    law = controller(name) or MPC(u_max=U_MAX, x_max=X_MAX, sample_time=0.02)
    return pendulum.simulate(
        START, T_FINAL, params=PLANTS[plant], controller=law, n_points=round(1000 * T_FINAL) + 1,
        u_max=U_MAX, x_max=X_MAX, sample_time=SAMPLE_TIMES.get(name),
    )  # fmt: skip


def test_the_table_has_the_four_controllers_on_the_model_and_on_each_model_error(limits_once):
    out = printed(LIMITS)
    assert "sampled (zero-order hold): trajectory LQR at 500 Hz, NMPC at 50 Hz" in out
    assert "continuous feedback: law (9), energy-LQR" in out
    assert "|u| <= 20 N, |x| <= 0.5 m" in out and "the plant also m x 1.2 and l x 1.2" in out
    rows = [line for line in out.splitlines() if line.startswith(tuple(PLANTS))]
    expected = [(plant, label) for plant in PLANTS for label in LABELS.values()]
    assert len(rows) == len(expected), out
    for line, (plant, label) in zip(rows, expected, strict=True):
        assert line.startswith(plant) and f" {label} " in line, line
    assert out.count("off-track at ") >= 2  # law (9) and the energy-LQR leave a 0.5 m track: rows, not errors


def test_json_numbers_equal_a_direct_simulation_of_the_same_controller(report):
    assert set(report["runs"]) == set(PLANTS) and report["model_error"] == 0.2
    checks = [(plant, name) for plant in ("nominal",) for name in LABELS]
    checks += [("l x 1.2", "trajectory_lqr"), ("m x 1.2", "energy_lqr")]  # (an NMPC run costs ~5 s)
    for plant, name in checks:
        run, got = direct(plant, name), report["runs"][plant][name]
        metrics = run.metrics()
        assert got["status"] == run.status, (plant, name)
        assert got["t_end"] == pytest.approx(float(run.t[-1]), rel=1e-12)
        for key in ("swing_up_time", "peak_u", "peak_x"):
            value = getattr(metrics, key)
            if math.isnan(value):
                assert got[key] is None, (plant, name, key)
            else:
                assert got[key] == pytest.approx(value, rel=1e-9), (plant, name, key)
        work = float(np.trapezoid(np.abs(run.u * run.xdot), run.t))  # this file's own rule
        assert got["energy_used"] == pytest.approx(work, rel=1e-9), (plant, name)
    assert report["runs"]["nominal"]["mpc"]["solver_failures"] == 0


def test_the_sampled_controllers_never_exceed_the_limits(report):
    for plant in PLANTS:
        for name, sample_time in SAMPLE_TIMES.items():
            got = report["runs"][plant][name]
            assert got["sample_time"] == sample_time and got["peak_u"] <= U_MAX + 1e-12, (plant, name)
            assert got["peak_x"] <= X_MAX + 1e-12, (plant, name)  # an off-track run stops on the edge
    for name, sample_time in SAMPLE_TIMES.items():
        run = direct("nominal", name)
        assert run.status == "converged", (name, run.message)
        assert np.abs(run.u).max() <= U_MAX + 1e-12 and np.abs(run.x).max() <= X_MAX
        # a zero-order hold: the force changes only at the samples
        changes = run.t[1:][np.diff(run.u) != 0]
        assert np.allclose(changes / sample_time, np.round(changes / sample_time), atol=1e-6)


def test_a_controller_that_leaves_the_track_is_reported_as_off_track(report):
    law = report["runs"]["nominal"]["unified"]
    assert law["status"] == "off-track" and law["t_end"] < T_FINAL and law["peak_x"] == pytest.approx(X_MAX)
    assert "off-track" in law["message"]


def test_a_plan_that_is_not_found_is_a_failed_row_and_the_others_still_run(monkeypatch):
    import pendulum.commands._runs as runs
    from pendulum.errors import InputError

    def no_plan(*args):
        raise InputError("swing_up: IPOPT did not solve the 'time' problem (Infeasible_Problem_Detected)")

    monkeypatch.setattr(runs, "_plan", no_plan)
    argv = ["compare", "--u-max", "20", "--x-max", "0.5", "--t-final", "0.1", "--model-error", "0"]
    out = printed(argv)
    assert "trajectory LQR: swing_up: IPOPT did not solve" in out
    assert any(line.startswith("nominal    trajectory LQR  failed (no plan)") for line in out.splitlines()), out
    report = json.loads(printed([*argv, "--json"]))
    assert report["runs"]["nominal"]["trajectory_lqr"]["status"] == "failed"
    assert "Infeasible_Problem_Detected" in report["controllers"]["trajectory_lqr"]["plan"]["error"]
    assert report["runs"]["nominal"]["mpc"]["t_end"] == pytest.approx(0.1)


def test_json_describes_how_each_controller_was_made(report):
    made = report["controllers"]
    assert [made[name]["label"] for name in LABELS] == list(LABELS.values())
    assert [made[name]["sampled"] for name in LABELS] == [False, False, True, True]
    plan = made["trajectory_lqr"]["plan"]
    assert (plan["u_max"], plan["x_max"]) == pytest.approx((18.0, 0.4))
    assert plan["t_final"] == pytest.approx(controller("trajectory_lqr").t_final, rel=1e-12)
    for plant, params in PLANTS.items():
        assert report["plants"][plant]["params"]["J"] == pytest.approx(params.m * params.l**2 / 3, rel=1e-12)


def test_model_errors_scale_m_and_l_and_j_follows_unless_given():
    plants = model_errors({}, 0.2)
    assert list(plants) == ["nominal", "m x 1.2", "l x 1.2"]
    assert plants["l x 1.2"].J == pytest.approx(1.0 * 0.36**2 / 3, rel=1e-12)  # the paper's rod, J = m l^2 / 3
    assert plants["m x 1.2"].J == pytest.approx(1.2 * 0.3**2 / 3, rel=1e-12)
    assert model_errors({"J": 0.05, "M": 2.0}, -0.1)["l x 0.9"] == pendulum.Params(M=2.0, l=0.27, J=0.05)
    assert list(model_errors({}, 0.0)) == ["nominal"]


def test_plant_furuta_compares_its_two_swing_ups_as_the_library_runs_them():
    report = json.loads(printed(["compare", "--plant", "furuta", "--params", "L_r=0.09", "--t-final", "3", "--json"]))
    furuta = pendulum.plant("furuta")
    params = furuta.Params(L_r=0.09)
    assert report["plant"] == "furuta" and report["params"]["L_r"] == 0.09
    assert report["x0"] == [0.0, math.pi - 0.01, 0.0, 0.0]
    for law in (pendulum.EnergyLQR(params=params, k_E=3e4, R=50.0), pendulum.FurutaUnified()):
        run = pendulum.simulate(report["x0"], 3.0, params=params, controller=law, n_points=3001)
        got = report["runs"][law.name]
        assert got["status"] == run.status
        for key, value in run.metrics().as_dict().items():
            if isinstance(value, float) and math.isnan(value):
                assert got[key] is None, key
            else:
                assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-15), (law.name, key)
        work = float(np.trapezoid(np.abs(run.u * run.states[:, 2]), run.t))  # torque times the arm's rate
        assert got["energy_used"] == pytest.approx(work, rel=1e-9)


def test_plant_double_cartpole_prints_its_lqr_from_a_tilt():
    out = printed(["compare", "--plant", "double_cartpole", "--t-final", "2"])
    lines = out.splitlines()
    assert lines[0].startswith("double_cartpole: LQR from x = 0, theta1 = 0.1, theta2 = 0.1")
    assert any(line.split()[:2] == ["status", "converged"] for line in lines)
    assert any(line.startswith("peak_x") and " m " in line for line in lines)


def test_plant_cartpole_named_is_the_default(report):
    assert json.loads(printed([*LIMITS, "--json", "--plant", "cartpole"])) == report


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--x-max", "0.5"], "--x-max: the comparison under limits needs a finite force limit too: give --u-max"),
        (["--u-max", "20", "--x-max", "0.5", "--case", "2"], "--case 2 (x_ref = 3 m) is not compared under limits"),
        (["--u-max", "20", "--x-max", "0.5", "--model-error", "-1"], "--model-error must be a fraction above -1"),
        (["--u-max", "20", "--model-error", "0.2"], "--model-error is for the comparison under limits: give"),
        (["--u-max", "20", "--x-max", "0.005"], "--x-max 0.005 m: case 1 starts at x = 0.01 m"),
        (["--u-max", "20", "--x-max", "0"], "--x-max must be a positive finite track half-length"),
        (["--u-max", "20", "--x-max", "0.5", "--params", "q=1"], "--params: unknown name 'q'; expected one of M, m,"),
        (["--plant", "furuta", "--case", "1"], "--case is one of the paper's cart-pole runs; compare --plant furuta"),
        (["--plant", "furuta", "--model-error", "0.1"], "--model-error is the cart-pole's comparison under limits"),
        (["--plant", "furuta", "--params", "m=1"], "--params: unknown name 'm'; expected one of m_p, l_p, J_p, L_r"),
        (["--plant", "double_cartpole", "-o", "c.png"], "--output draws the cart-pole's 4 panels; leave it out"),
        (["--plant", "rotor"], "--plant: unknown plant 'rotor'"),
    ],
)
def test_bad_options_are_one_line_naming_the_option(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["compare", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())
