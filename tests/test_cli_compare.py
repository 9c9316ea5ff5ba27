"""``pendulum compare`` and ``pendulum animate``: the library's numbers, files read back, one-line errors."""

import json
import math

import numpy as np
import pytest
from PIL import Image

import pendulum
from pendulum.cli import main

PNG = b"\x89PNG\r\n\x1a\n"
HANGING = [0.01, math.pi, 0.0, 0.0]  # Section IV's start
X_REF = {1: 0.0, 2: 3.0}


def single_run(controller, t_final):
    """The run the command documents: the default method and tolerances on a 1 ms grid, the paper's plant."""
    return pendulum.simulate(
        HANGING,
        t_final,
        controller=controller,
        n_points=round(1000 * t_final) + 1,
    )


def test_compare_json_numbers_equal_the_metrics_of_the_two_single_simulations(capsys):
    assert main(["compare", "--json", "--t-final", "12"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["cases"]) == {"1", "2"}
    for number, x_ref in X_REF.items():
        for key, controller in (
            ("unified", pendulum.Unified(x_ref=x_ref)),
            ("energy_lqr", pendulum.EnergyLQR(x_ref=x_ref)),
        ):
            traj = single_run(controller, 12.0)
            expected = traj.metrics().as_dict()
            expected["energy_used"] = float(np.trapezoid(np.abs(traj.u * traj.xdot), traj.t))  # the test's own rule
            got = report["cases"][str(number)][key]
            assert set(got) == set(expected)
            for name, value in expected.items():
                if isinstance(value, float) and math.isnan(value):
                    assert got[name] is None, name
                else:
                    assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-15), (number, key, name)
    assert report["controllers"]["energy_lqr"]["gains"]["k_E"] == 1.0


def test_compare_prints_the_table_and_writes_the_overlay(tmp_path, capsys):
    target = tmp_path / "compare.png"
    assert main(["compare", "--case", "1", "--t-final", "5", "-o", str(target)]) == 0
    out = capsys.readouterr().out
    assert target.read_bytes()[:8] == PNG
    header = out.splitlines()[1]
    assert "case 1: law (9)" in header and "case 1: energy-LQR" in header and "case 2" not in header
    for name in ("swing_up_time", "settling_time_x", "oscillations", "peak_u", "peak_x", "final_error", "energy_used"):
        assert any(line.startswith(name) for line in out.splitlines()), name
    assert f"figure written to {target}" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["compare", "--u-max", "-50"], "--u-max must be a positive finite force in N"),
        (["compare", "-o", "/no/such/dir/c.png"], "does not exist"),
        (["compare", "--t-final", "-1"], "--t-final must be a positive number"),
        (["animate", "--case", "1", "-o", "swingup.avi"], "the animation is a .gif or an .mp4"),
        (["animate", "--case", "1", "--fps", "0", "-o", "a.gif"], "--fps must be from 1 to 60"),
        (["animate", "--compare", "--controller", "energy-lqr", "-o", "a.gif"], "leave out --controller"),
        (["animate", "--controller", "lqr", "-o", "a.gif"], "invalid choice: 'lqr'"),
        (["animate", "--still", "99", "-o", "a.png"], "--still must be a time from 0"),
    ],
)
def test_bad_command_lines_give_one_line_and_exit_2(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("controller", ["unified", "energy-lqr"])
def test_animate_writes_a_gif_with_one_frame_per_thirtieth_of_a_second(tmp_path, capsys, controller):
    target = tmp_path / "swingup.gif"
    assert main(["animate", "--case", "1", "--controller", controller, "--t-final", "1", "-o", str(target)]) == 0
    with Image.open(target) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == 1 + math.floor(1.0 * 30)  # frames at 0, 1/30, ..., 1 s
        assert gif.info["duration"] in (30, 40)  # 1/30 s, in the GIF's 10 ms units
    assert "31 frames" in capsys.readouterr().out


def test_animate_compare_draws_two_rows_and_still_writes_one_frame(tmp_path):
    one, two = tmp_path / "one.png", tmp_path / "two.png"
    assert main(["animate", "--case", "2", "--t-final", "2", "--still", "1.0", "-o", str(one)]) == 0
    assert main(["animate", "--case", "2", "--compare", "--t-final", "2", "--still", "1.0", "-o", str(two)]) == 0
    with Image.open(one) as a, Image.open(two) as b:
        assert a.format == b.format == "PNG" and a.width == b.width and b.height > a.height


def test_a_frame_shows_the_cart_the_pole_the_time_and_the_force_of_each_run():
    from pendulum.paper import cart_pole_frame

    runs = [
        (name, pendulum.simulate(HANGING, 2.0, controller=c, n_points=201))
        for name, c in (("law (9)", pendulum.Unified()), ("energy-LQR", pendulum.EnergyLQR()))
    ]
    fig = cart_pole_frame(runs, 1.0)
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["law (9)", "energy-LQR"]
    for ax, (_, traj) in zip(fig.axes, runs, strict=True):
        rod, pivot = ax.get_lines()[-2:]
        x, theta, l = traj.states[100, 0], traj.states[100, 1], pendulum.Params().l
        np.testing.assert_allclose(rod.get_xydata(), [[x, 0.0], [x + 2 * l * np.sin(theta), 2 * l * np.cos(theta)]])
        np.testing.assert_allclose(pivot.get_xydata(), [[x, 0.0]])
        assert ax.patches[0].get_x() + ax.patches[0].get_width() / 2 == pytest.approx(x)  # the cart, centred
        assert ax.texts[0].get_text() == f"t = {1.0:6.2f} s\nF = {traj.u[100]:7.1f} N"


def test_compare_under_a_force_limit_clips_both_controllers(capsys):
    from pendulum.cli import main

    assert main(["compare", "--case", "1", "--t-final", "2", "--u-max", "20", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["u_max"] == 20.0
    for metrics in report["cases"]["1"].values():
        assert metrics["peak_u"] <= 20.0 + 1e-9
    assert main(["compare", "--u-max", "0"]) == 2
