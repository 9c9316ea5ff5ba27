"""``pendulum animate --plant NAME`` (issue 19, item 6): each plant drawn as its conventions place it.

The drawn geometry is checked against positions computed here from the plants' stated conventions
(derive/plants/*.py docstrings), at the command's own run at the frame's time: the figure the command
saves is caught on its way to ``save_figure``.
"""

import math

import numpy as np
import pytest
from PIL import Image

import pendulum
from pendulum.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def caught(monkeypatch):
    """The (runs, t, figure) of every still frame the command draws, as it draws it."""
    import pendulum.paper

    frames = []
    draw = pendulum.paper.cart_pole_frame

    def catching(runs, t, **options):
        fig = draw(runs, t, **options)
        frames.append((runs, t, fig))
        return fig

    monkeypatch.setattr(pendulum.paper, "cart_pole_frame", catching)
    return frames


def still(tmp_path, *argv):
    """Run ``pendulum animate ... --still`` to a PNG in ``tmp_path``; return its path."""
    target = tmp_path / "frame.png"
    assert main(["animate", "--t-final", "1", "--dpi", "30", "-o", str(target), "--quiet", *argv]) == 0
    assert target.read_bytes()[:8] == PNG
    return target


def index_at(traj, t):
    return int(np.argmin(np.abs(traj.t - t)))


@pytest.mark.parametrize(
    "argv",
    [
        ["--plant", "furuta"],
        ["--plant", "furuta", "--controller", "energy-lqr"],
        ["--plant", "furuta", "--controller", "furuta-unified"],
        ["--plant", "double_cartpole"],
    ],
)
def test_each_plant_and_controller_writes_a_still_frame_of_its_run(tmp_path, caught, argv):
    still(tmp_path, *argv, "--still", "0.5")
    ((runs, t, _),) = caught
    ((label, traj),) = runs
    assert traj.plant.name == argv[1] and t == 0.5 and label.startswith(f"{argv[1]}: ")
    assert traj.t[-1] == pytest.approx(1.0) and traj.t.size == 301  # the cart-pole's grid, 300 per second


def test_the_default_starts_are_a_tilt_for_the_lqr_and_just_off_hanging_for_a_swing_up(tmp_path, caught):
    still(tmp_path, "--plant", "double_cartpole", "--still", "0")
    still(tmp_path, "--plant", "furuta", "--controller", "furuta-unified", "--still", "0")
    (double, _, _), (furuta, _, _) = caught
    np.testing.assert_array_equal(double[0][1].states[0], [0.0, 0.1, 0.1, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(furuta[0][1].states[0], [0.0, math.pi - 0.01, 0.0, 0.0])
    assert isinstance(furuta[0][1].controller, pendulum.FurutaUnified)


def test_a_furuta_gif_is_written_frame_by_frame_at_the_asked_rate(tmp_path, capsys):
    target = tmp_path / "furuta.gif"
    argv = ["animate", "--plant", "furuta", "--controller", "furuta-unified", "--t-final", "1", "--fps", "10"]
    assert main([*argv, "--dpi", "30", "-o", str(target), "--quiet"]) == 0
    with Image.open(target) as gif:
        assert gif.format == "GIF" and gif.n_frames == 11  # frames at 0, 0.1, ..., 1 s
        assert gif.info["duration"] == 100
    assert "11 frames at 10 per second" in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == ["furuta.gif"]  # through a temporary name, none left


def test_the_furuta_frame_puts_arm_and_pendulum_where_the_convention_does(tmp_path, caught):
    # non-default lengths, so that the drawing must read them from the run's params
    # the frame at t = 0 is the given start: a state where every term of the convention counts
    still(tmp_path, "--plant", "furuta", "--controller", "lqr", "--params", "L_r=0.1,l_p=0.05",
          "--x0", "0.4,0.5,0,0", "--x-max", "2.5", "--still", "0")  # fmt: skip
    ((runs, t, fig),) = caught
    traj = runs[0][1]
    phi, theta = traj.states[index_at(traj, t), :2]
    assert abs(math.sin(theta)) > 0.2 and abs(math.sin(phi)) > 0.05  # a frame where every term counts
    L_r, l_p = 0.1, 0.05
    pivot = np.array([L_r * math.cos(phi), L_r * math.sin(phi), 0.0])
    # the convention's centre of mass at 2 l_p: the rod's tip
    tip = np.array([
        L_r * math.cos(phi) + 2 * l_p * math.sin(theta) * math.sin(phi),
        L_r * math.sin(phi) - 2 * l_p * math.sin(theta) * math.cos(phi),
        2 * l_p * math.cos(theta),
    ])  # fmt: skip
    top, side = fig.axes
    arm, shadow, top_pivot = top.get_lines()[-3:]
    np.testing.assert_allclose(arm.get_xydata(), [[0.0, 0.0], pivot[:2]], atol=1e-12)
    np.testing.assert_allclose(shadow.get_xydata(), [pivot[:2], tip[:2]], atol=1e-12)
    np.testing.assert_allclose(top_pivot.get_xydata(), [pivot[:2]], atol=1e-12)
    # seen along the arm: the viewer's right is arm x up = (sin(phi), -cos(phi), 0)
    right = np.cross([math.cos(phi), math.sin(phi), 0.0], [0.0, 0.0, 1.0])
    rod, side_pivot = side.get_lines()[-2:]
    np.testing.assert_allclose(rod.get_xydata(), [[0.0, 0.0], [(tip - pivot) @ right, tip[2]]], atol=1e-12)
    np.testing.assert_allclose(side_pivot.get_xydata(), [[0.0, 0.0]])
    assert np.linalg.norm(rod.get_xydata()[1]) == pytest.approx(2 * l_p)
    rays = [line.get_xydata()[1] for line in top.get_lines() if len(line.get_xydata()) == 2][:2]
    np.testing.assert_allclose(np.arctan2(*np.array(rays).T[::-1]), [-2.5, 2.5])  # the arm's limits, phi = +-x_max
    assert side.texts[0].get_text() == f"t = {t:6.2f} s\ntau = {traj.u[index_at(traj, t)]:7.4f} N m"


def test_the_double_cartpole_frame_puts_cart_joint_and_tip_where_the_convention_does(tmp_path, caught):
    still(tmp_path, "--plant", "double_cartpole", "--x0=0.2,0.3,-0.2,0,0,0", "--params", "L1=0.6,l2=0.25",
          "--x-max", "1.5", "--still", "0.3")  # fmt: skip
    ((runs, t, fig),) = caught
    traj = runs[0][1]
    i = index_at(traj, t)
    x, theta1, theta2 = traj.states[i, :3]
    joint = np.array([x + 0.6 * math.sin(theta1), 0.6 * math.cos(theta1)])
    tip = joint + 2 * 0.25 * np.array([math.sin(theta2), math.cos(theta2)])
    assert np.linalg.norm(tip - joint) == pytest.approx(0.5) and abs(theta1 - theta2) > 0.05
    (ax,) = fig.axes
    link1, link2, pivot, joint_marker = ax.get_lines()[-4:]
    np.testing.assert_allclose(link1.get_xydata(), [[x, 0.0], joint], atol=1e-12)
    np.testing.assert_allclose(link2.get_xydata(), [joint, tip], atol=1e-12)
    np.testing.assert_allclose(pivot.get_xydata(), [[x, 0.0]])
    np.testing.assert_allclose(joint_marker.get_xydata(), [joint], atol=1e-12)
    cart = ax.patches[0]
    assert cart.get_x() + cart.get_width() / 2 == pytest.approx(x)
    ends = sorted(line.get_xdata()[0] for line in ax.get_lines() if abs(line.get_xdata()[0]) == 1.5)
    assert ends == [-1.5, 1.5]  # the track's ends under --x-max
    assert ax.texts[0].get_text() == f"t = {t:6.2f} s\nF = {traj.u[i]:7.1f} N"


@pytest.fixture(scope="module")
def own_plant(tmp_path_factory):
    """A plant of one's own with no drawing: the Furuta model's generated module under another name."""
    path = tmp_path_factory.mktemp("plants") / "drawless_rotary.py"
    path.write_text('from pendulum.generated.plants.furuta import *  # noqa: F403\n\nNAME = "drawless_rotary"\n')
    return pendulum.load_plant(path)


def test_a_plant_without_a_drawing_is_traced_coordinate_by_coordinate(tmp_path, caught, own_plant):
    from pendulum.paper._scenes import SCENES

    assert own_plant.name not in SCENES
    still(tmp_path, "--plant", own_plant.name, "--still", "0.5")
    ((runs, t, fig),) = caught
    traj = runs[0][1]
    i = index_at(traj, t)
    coordinates, inputs = fig.axes
    traces = coordinates.get_lines()
    assert [line.get_label() for line in traces[:2]] == ["phi (rad)", "theta (rad)"]
    for k, trace in enumerate(traces[:2]):  # drawn up to the frame's time, a dot at its value
        np.testing.assert_array_equal(trace.get_xydata(), np.column_stack([traj.t[: i + 1], traj.states[: i + 1, k]]))
        np.testing.assert_array_equal(traces[2 + k].get_xydata(), [[traj.t[i], traj.states[i, k]]])
    np.testing.assert_array_equal(inputs.get_lines()[0].get_ydata(), traj.u[: i + 1])
    assert inputs.get_ylabel() == "tau (N m)"
    assert coordinates.get_xlim() == (0.0, 1.0)  # the whole run's time axis, from the first frame on
    target = tmp_path / "own.gif"
    assert main(["animate", "--plant", own_plant.name, "--t-final", "0.5", "--fps", "4", "--dpi", "20",
                 "-o", str(target), "--quiet"]) == 0  # fmt: skip
    with Image.open(target) as gif:
        assert gif.n_frames == 3


def test_plant_cartpole_named_is_the_default(tmp_path):
    default = still(tmp_path, "--still", "0.5").read_bytes()
    assert still(tmp_path, "--plant", "cartpole", "--still", "0.5").read_bytes() == default


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--plant", "furuta", "--case", "2"], "--case is one of the paper's cart-pole runs; for --plant furuta give"),
        (["--plant", "furuta", "--gains", "k1=2"], "--gains sets law (9)'s gains on the cart-pole"),
        (["--plant", "double_cartpole", "--compare"], "leave out --compare"),
        (["--plant", "furuta", "--params", "m=1"], "--params: unknown name 'm'; expected one of m_p, l_p, J_p, L_r"),
        (["--plant", "furuta", "--x0", "0,0.1"], "--x0: expected 4 comma-separated numbers phi,theta,phidot,thetadot"),
        (["--plant", "double_cartpole", "--x0", "0,0.1,0,0"], "--x0: expected 6 comma-separated numbers x,theta1"),
        (["--plant", "furuta", "--controller", "unified"], "--controller unified is the cart-pole's law (9)"),
        (["--plant", "double_cartpole", "--controller", "energy-lqr"], "not a controller of the double_cartpole"),
        (["--plant", "rotor"], "--plant: unknown plant 'rotor'"),
        (["--controller", "furuta-unified"], "invalid choice: 'furuta-unified' for the cart-pole"),
    ],
)
def test_cart_pole_options_and_bad_plant_input_are_one_line_naming_the_option(argv, message, capsys, tmp_path):
    assert main(["animate", "--t-final", "1", "-o", str(tmp_path / "a.gif"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.iterdir())
