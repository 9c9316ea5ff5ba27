"""Small frictions of a new user: short reprs, and controllers from plain gains or a function get a remedy that runs."""

import os
import shutil

import numpy as np
import pytest

import pendulum


def test_a_trajectory_prints_its_method_span_size_and_status_in_one_line():
    text = repr(pendulum.simulate([0.01, np.pi, 0.0, 0.0], 20.0, u_max=50.0))
    assert "\n" not in text and len(text) < 200, text
    for part in ("t=[0, 20] s", "n_points=2001", "status='", "u_max=50"):
        assert part in text, text


def test_a_batch_prints_its_size_and_status_counts_in_one_line():
    x0 = np.zeros((1000, 4))
    x0[:, 1] = np.linspace(-0.1, 0.1, 1000)
    text = repr(pendulum.simulate_batch(x0, 2.0, n_points=201))
    assert "\n" not in text and len(text) < 200, text
    assert "runs=1000" in text and "n_points=201" in text and "status={" in text, text


def test_a_gain_vector_or_a_python_function_as_controller_gets_the_remedy_that_wraps_it():
    import casadi as ca
    import control
    import pytest

    for given, words in (
        (np.array([1.0, 2.0, 3.0, 4.0]), "pendulum.LinearFeedback(K"),
        (lambda x: 0.0, "ca.Function('law'"),
    ):
        with pytest.raises(TypeError, match="must be a controller") as error:
            pendulum.simulate([0.0, 0.1, 0.0, 0.0], 1.0, controller=given)
        assert words in str(error.value)
    # the remedy runs: python-control's LQR through the product, against the linear model
    A, B = pendulum.open_loop_linearization("up")
    K, _, _ = control.lqr(A, B, np.eye(4), 1.0)  # B is (4, 1), as control.lqr takes it
    assert np.linalg.eigvals(A - B @ K).real.max() < 0  # the linear closed loop is stable ...
    final = pendulum.simulate([0.0, 0.05, 0.0, 0.0], 10.0, controller=pendulum.LinearFeedback(K)).states[-1]
    assert np.abs(final).max() < 1e-2  # ... and the simulated nonlinear one decays from near upright
    x, k, p = ca.SX.sym("x", 4), ca.SX.sym("k", 4), ca.SX.sym("p", 6)  # the same law written by hand
    mine = pendulum.CasadiController(ca.Function("lqr", [x, k, p], [-k.T @ x]), np.ravel(K))
    np.testing.assert_allclose(
        pendulum.simulate([0.0, 0.05, 0.0, 0.0], 10.0, controller=mine).states[-1], final, rtol=0, atol=1e-9
    )


def test_linear_feedback_from_control_lqr_matches_the_linear_closed_loops_eigenvalues_and_takes_per_run_rows():
    import control

    A, B = pendulum.open_loop_linearization("up")
    K, _, closed = control.lqr(A, B, np.diag([1.0, 10.0, 1.0, 1.0]), 0.1)
    lqr = pendulum.LinearFeedback(K, x_ref=0.5)
    eigenvalues = pendulum.eigenvalues([0.5, 0.0, 0.0, 0.0], controller=lqr)
    np.testing.assert_allclose(np.sort_complex(eigenvalues), np.sort_complex(closed), rtol=1e-9)
    rows = np.column_stack([np.tile(np.ravel(K), (3, 1)), [0.0, 0.5, 1.0]])  # per-run x_ref
    batch = pendulum.simulate_batch(np.tile([0.0, 0.2, 0.0, 0.0], (3, 1)), 10.0, controller=lqr, gains=rows)
    assert batch.status.tolist() == ["converged"] * 3
    np.testing.assert_allclose(batch.final[:, 0], [0.0, 0.5, 1.0], atol=1e-3)
    assert lqr.with_gains(rows[2]).x_ref == 1.0 and isinstance(lqr.with_gains(rows[2]), pendulum.LinearFeedback)
    with pytest.raises(ValueError, match="K must be 4 gains"):
        pendulum.LinearFeedback(np.ones((2, 4)))


def test_energy_lqr_takes_r_as_a_number_or_as_control_lqrs_one_by_one_matrix():
    assert pendulum.EnergyLQR(R=np.array([[0.11]])).R == pendulum.EnergyLQR(R=0.11).R == 0.11


def test_the_angle_panel_shows_the_wrapped_angle_and_its_labelled_upright_target():
    from pendulum.paper import response_figure

    traj = pendulum.simulate([0.01, np.pi, 0.0, 0.0], 5.0)
    fig = response_figure(traj)
    labels = [text.get_text() for text in fig.axes[1].get_legend().get_texts()]
    assert labels == ["upright, θ = 0"]
    line = fig.axes[1].get_lines()[0]
    shown = np.asarray(line.get_ydata(), dtype=float)
    assert np.nanmax(np.abs(shown)) <= np.pi and fig.axes[1].get_ylim() == (-np.pi, np.pi)
    # the same angle, modulo 2 pi, with the line broken (NaN) where it wraps
    finite = shown[np.isfinite(shown)]
    np.testing.assert_allclose(np.cos(finite), np.cos(traj.theta), atol=1e-12)
    np.testing.assert_allclose(np.sin(finite), np.sin(traj.theta), atol=1e-12)


def test_the_basin_figure_draws_its_stars_whole_and_its_caption_outside_the_cells():
    from pendulum import studies

    fig = studies.basin_figure(studies.basin((5, 5), settings=studies.RunSettings(t_final=1.0), progress=False))
    for ax in fig.axes[:2]:
        stars = [line for line in ax.get_lines() if line.get_marker() == "*"]
        assert len(stars) == 2 and not any(star.get_clip_on() for star in stars)
        assert not ax.texts  # no caption box over the bottom row of cells
    assert fig.get_supxlabel().startswith("☆ hanging")


def test_animate_takes_the_run_options_of_simulate_and_animates_that_run(tmp_path):
    from PIL import Image

    from pendulum.cli import main

    gif = tmp_path / "run.gif"
    argv = ["animate", "--t-final", "1", "--dpi", "30", "-o", str(gif), "--x0=0,3.1,0,0", "--params", "m=1.2"]
    assert main([*argv, "--gains", "k2=150", "--u-max", "60", "--quiet"]) == 0
    with Image.open(gif) as image:
        assert image.n_frames == 31
    # on a short track the run, and so the animation, ends where the cart leaves it (CVODES's event)
    assert main(["animate", "--t-final", "3", "--dpi", "30", "--x-max", "0.5", "-o", str(gif), "--quiet"]) == 0
    reference = pendulum.simulate([0.01, np.pi, 0, 0], 3.0, x_max=0.5, method="dop853", rtol=1e-10, atol=1e-10)
    with Image.open(gif) as image:
        assert image.n_frames == int(reference.t[-1] * 30) + 1


def test_a_progress_bar_of_the_frames_shows_on_a_terminal(tmp_path, monkeypatch, capsys):
    import sys

    from pendulum.paper import save_animation

    traj = pendulum.simulate([0.01, np.pi, 0.0, 0.0], 0.5, n_points=151)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    save_animation([("law (9)", traj)], str(tmp_path / "a.gif"), fps=10.0, dpi=30.0, progress=True)
    assert "frames" in capsys.readouterr().err


def test_a_new_law_says_once_on_a_terminal_that_it_is_compiling_and_quiet_silences_it(tmp_path, monkeypatch, capsys):
    import sys

    import casadi as ca

    from pendulum.simulation import set_compile_notes

    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(tmp_path / "cache"))  # cold: this law is compiled here
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    x, k, p = ca.SX.sym("x", 4), ca.SX.sym("k", 4), ca.SX.sym("p", 6)
    law = pendulum.CasadiController(ca.Function("noted_law", [x, k, p], [-k.T @ x + 1e-3 * x[1] ** 3]), [1, 40, 2, 8])
    pendulum.simulate([0.0, 0.1, 0.0, 0.0], 1.0, controller=law, method="dop853")
    first = capsys.readouterr().err
    assert "pendulum: compiling" in first and "(once: cached in" in first and first.rstrip().endswith(" s"), first
    pendulum.simulate([0.0, 0.1, 0.0, 0.0], 1.0, controller=law, method="dop853")
    assert capsys.readouterr().err == ""  # cached: nothing to say
    set_compile_notes(False)
    try:
        other = law.with_gains([1, 41, 2, 8])  # same law: still cached; a new one, silenced
        new = pendulum.CasadiController(
            ca.Function("quiet_law", [x, k, p], [-k.T @ x - 1e-3 * x[0] ** 3]), [1, 40, 2, 8]
        )
        pendulum.simulate([0.0, 0.1, 0.0, 0.0], 1.0, controller=other, method="dop853")
        pendulum.simulate([0.0, 0.1, 0.0, 0.0], 1.0, controller=new, method="dop853")
    finally:
        set_compile_notes(True)
    assert capsys.readouterr().err == ""


@pytest.mark.skipif(shutil.which("ffprobe") is None, reason="ffmpeg/ffprobe are not installed (Debian: ffmpeg)")
def test_animate_writes_an_mp4_with_every_frame_where_ffmpeg_is_installed(tmp_path):
    import subprocess

    from pendulum.cli import main

    target = tmp_path / "run.mp4"
    assert main(["animate", "--t-final", "2", "--dpi", "30", "-o", str(target), "--quiet"]) == 0
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=nb_read_frames,r_frame_rate,codec_name", "-of", "csv=p=0", str(target)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert probe.stdout.strip() == "h264,30/1,61"
    assert os.listdir(tmp_path) == ["run.mp4"]  # written through a temporary name, none left


def test_an_mp4_without_ffmpeg_is_refused_before_the_simulation_naming_the_remedy(tmp_path, monkeypatch, capsys):
    from pendulum.cli import main

    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert main(["animate", "-o", str(tmp_path / "run.mp4")]) == 2
    assert "an .mp4 needs ffmpeg" in capsys.readouterr().err
    assert not os.listdir(tmp_path)
