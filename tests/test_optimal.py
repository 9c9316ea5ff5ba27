"""Optimal swing-up by direct transcription (issue 20, item 1): two transcriptions against each other, an
analytic minimum-time case, the limits, and a CVODES re-integration of the optimal input."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pendulum
from pendulum.errors import InputError
from pendulum.optimal import swing_up

ROOT = Path(__file__).resolve().parent.parent

# A cart alone on a frictionless track (a plant that ships nowhere else): its rest-to-rest move of length d
# in least time at |F| <= F_max is bang-bang, T* = 2 sqrt(d M / F_max).
CART = '''"""A cart alone on a track."""

import sympy as sp

from derive.plants import Parameter, PlantSpec

x, xdot = sp.symbols("x xdot", real=True)
M = sp.Symbol("M", positive=True)
beta = sp.Symbol("beta", nonnegative=True)
F = sp.Symbol("F", real=True)

SPEC = PlantSpec(
    name="cart_alone",
    summary="a cart on a track",
    coordinates=(x,),
    velocities=(xdot,),
    angles=(),
    parameters=(
        Parameter(M, "kg", 2.0, "positive", "cart mass"),
        Parameter(beta, "N s/m", 0.0, "nonnegative", "friction"),
    ),
    kinetic=M * xdot**2 / 2,
    potential=sp.Integer(0),
    dissipation=beta * xdot**2 / 2,
    input=F,
    input_unit="N",
    input_meaning="the force on the cart",
    input_force=(F,),
    equilibria={"up": (0,)},
)
'''


@pytest.fixture(scope="module")
def minimum_time():
    """The paper's plant, hanging to upright at rest, |u| <= 20 N, |x| <= 0.5 m, 60 intervals, per transcription."""
    return {name: swing_up(u_max=20.0, x_max=0.5, intervals=60, transcription=name)
            for name in ("radau", "multiple-shooting")}  # fmt: skip


def test_collocation_and_multiple_shooting_agree_on_the_minimum_swing_up_time(minimum_time):
    times = {name: best.t_final for name, best in minimum_time.items()}
    assert all(best.report["success"] for best in minimum_time.values())
    assert abs(times["radau"] - times["multiple-shooting"]) <= 0.01 * times["radau"], times
    assert 0.9 < times["radau"] < 1.2, times  # (the first check: about 1.05 s)


def test_the_optimal_input_keeps_the_limits_and_cvodes_re_integrates_the_transcription(minimum_time):
    for best in minimum_time.values():
        check = best.verify()
        assert check["max_input_violation"] <= 1e-6 and check["max_track_violation"] <= 1e-6, check
        assert check["max_state_deviation"] <= 1e-5, check
        np.testing.assert_allclose(best.states[0], [0.0, math.pi, 0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(best.states[-1], 0.0, atol=1e-9)
        assert np.abs(best.states[:, 0]).max() <= 0.5 + 1e-6
        assert best.u(0.0) == best.inputs[0] and best.u(best.t_final) == best.inputs[-1]


def test_the_minimum_time_move_of_a_cart_alone_is_bang_bang_in_its_closed_form_time(tmp_path):
    spec = tmp_path / "cart_alone.py"
    spec.write_text(CART)
    done = subprocess.run([sys.executable, "-m", "derive", "--spec", str(spec), "--out", str(tmp_path)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    cart = pendulum.load_plant(tmp_path / "cart_alone.py")
    d, F_max, M = 0.5, 20.0, 2.0
    best = swing_up(params=cart.Params(M=M), u_max=F_max, start=[0.0, 0.0], target=[d, 0.0], intervals=40)
    assert best.t_final == pytest.approx(2 * math.sqrt(d * M / F_max), rel=1e-6)
    # full force forward for the first half, full force back for the second
    half = best.inputs.size // 2
    np.testing.assert_allclose(best.inputs[:half], F_max, rtol=1e-6)
    np.testing.assert_allclose(best.inputs[half:], -F_max, rtol=1e-6)


def test_the_least_peak_force_over_a_fixed_horizon_and_its_epigraph():
    # A local optimum (the problem is not convex: IPOPT found 8.46 N at 50 intervals and 14.0 N at 100), below
    # the 20 N at which the swing-up takes its least time of about 1.05 s: 2 s leave room for less.
    best = swing_up(objective="force", u_max=50.0, x_max=0.5, t_final=2.0, intervals=50)
    assert best.report["success"] and best.value < 20.0
    assert np.abs(best.inputs).max() <= best.value + 1e-6
    check = best.verify()
    # the track is bounded at the collocation points; between them, within the transcription's accuracy
    assert check["max_track_violation"] <= 1e-3 and check["max_state_deviation"] <= 1e-3, check


def test_a_warm_start_from_a_solution_or_a_simulated_swing_up_reaches_the_same_least_time(minimum_time):
    radau = minimum_time["radau"]
    # from its own solution: the same optimum, in fewer iterations than from the straight line
    again = swing_up(u_max=20.0, x_max=0.5, intervals=60, initial=radau)
    assert again.report["success"] and again.t_final == pytest.approx(radau.t_final, rel=1e-6)
    assert again.report["iterations"] < radau.report["iterations"]
    # from law (9)'s simulated swing-up (443 N, 2 m of track: far from feasible here), clipped to the limit, over
    # 1.5 s (it is upright at 1.24 s; from its 2 s run IPOPT takes 266 iterations, and from its 4 s run, with
    # more than two seconds of balancing in the guess, it finds no solution)
    run = pendulum.simulate([0.01, math.pi, 0.0, 0.0], 1.5)
    warmed = swing_up(u_max=20.0, x_max=0.5, intervals=60, initial=run)
    assert warmed.report["success"], warmed.report
    check = warmed.verify()
    assert check["max_input_violation"] <= 1e-6 and check["max_track_violation"] <= 1e-6, check
    # both are local optima of one non-convex problem: from these two starts, the same one
    assert warmed.t_final == pytest.approx(radau.t_final, rel=0.01)


def test_a_warm_start_of_another_kind_or_plant_is_a_type_error_naming_it():
    from pendulum.errors import InputTypeError

    with pytest.raises(InputTypeError, match="initial must be an OptimalTrajectory or a pendulum Trajectory"):
        swing_up(initial=np.zeros((10, 4)))
    furuta = pendulum.plant("furuta")
    run = pendulum.simulate(
        [0.0, 0.1, 0.0, 0.0], 0.5, params=furuta.Params(), controller=pendulum.LQR(params=furuta.Params())
    )
    with pytest.raises(InputTypeError, match="initial is a trajectory of the 'furuta' plant"):
        swing_up(initial=run)


def test_bad_requests_name_what_is_wrong():
    with pytest.raises(InputError, match="objective must be one of 'time', 'force', 'effort'"):
        swing_up(objective="speed")
    with pytest.raises(InputError, match="transcription must be one of 'radau', 'legendre', 'multiple-shooting'"):
        swing_up(transcription="euler")
    with pytest.raises(InputError, match="objective='force' needs a fixed t_final"):
        swing_up(objective="force")
    with pytest.raises(InputError, match=r"start: \|x\| = 1 is beyond x_max = 0.5"):
        swing_up(start=[1.0, math.pi, 0.0, 0.0], x_max=0.5)
    with pytest.raises(TypeError):
        swing_up(pendulum.Params())  # params is keyword-only


def test_the_command_line_solves_the_least_time_swing_up_and_draws_it(tmp_path, capsys):
    import json

    from pendulum.cli import main

    figure = tmp_path / "best.png"
    argv = ["optimize", "swingup", "--u-max", "20", "--x-max", "0.5", "--intervals", "40", "--plot", str(figure)]
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ipopt"]["success"] and report["peak_u"] <= 20.0 + 1e-6 and figure.stat().st_size > 0
    assert 0.9 < report["t_final"] < 1.2 and report["verify"]["max_input_violation"] <= 1e-6
    assert main(["optimize", "swingup", "--objective", "force"]) == 2
    assert "needs a fixed t_final" in capsys.readouterr().err
