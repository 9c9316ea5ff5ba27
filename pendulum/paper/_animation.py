"""Animations of simulated runs: the cart on its track, the pole, the time and the force (matplotlib, Agg).

The pole is drawn as the uniform rod of the paper's plant: length ``2 l`` from
the pivot, so that its centre of mass is at ``l``.  Frames are taken from the
run's output grid at multiples of ``1 / fps`` (nearest output time), so the
output spacing must be at most ``1 / fps``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from pendulum._figure import agg_figure
from pendulum.simulation import Trajectory

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not with the package
    from matplotlib.figure import Figure

__all__ = ["animation_frame_times", "cart_pole_frame", "save_animation"]


def animation_frame_times(t, fps: float = 30.0) -> np.ndarray:
    """Indices into the output times ``t`` of the frames of an animation at ``fps`` frames per second.

    Frame ``k`` shows the output time nearest to ``t[0] + k / fps``, for every
    such time up to ``t[-1]``: ``floor((t[-1] - t[0]) fps) + 1`` frames.

    Parameters
    ----------
    t : array_like, shape (N,)
        Output times of the run, s, increasing.
    fps : float
        Frames per second (> 0).

    Returns
    -------
    numpy.ndarray of int

    Raises
    ------
    ValueError
        If ``fps`` is not positive, or the output grid is coarser than ``1 / fps``.

    Examples
    --------
    >>> animation_frame_times([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], fps=50.0).tolist()
    [0, 2, 4]
    """
    t = np.asarray(t, dtype=float)
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number of frames per second, got {fps!r}")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be at least two increasing output times")
    spacing = float(np.max(np.diff(t)))
    if spacing > 1.0 / fps * (1 + 1e-9):
        raise ValueError(
            f"the output grid ({spacing:.4g} s) is coarser than one frame ({1 / fps:.4g} s); "
            "simulate with more output times"
        )
    n_frames = int(np.floor((t[-1] - t[0]) * fps * (1 + 1e-12))) + 1
    wanted = t[0] + np.arange(n_frames) / fps
    right = np.clip(np.searchsorted(t, wanted), 1, t.size - 1)
    nearer_left = (wanted - t[right - 1]) <= (t[right] - wanted)
    return np.where(nearer_left, right - 1, right)


def _check_runs(runs) -> list[tuple[str, Trajectory]]:
    runs = list(runs)
    if not runs:
        raise ValueError("runs must hold at least one (label, Trajectory) pair")
    for label, traj in runs:
        if not isinstance(label, str) or not isinstance(traj, Trajectory):
            raise TypeError(
                f"runs must be (str, Trajectory) pairs, got ({type(label).__name__}, {type(traj).__name__})"
            )
    t = runs[0][1].t
    if any(traj.t.shape != t.shape or not np.array_equal(traj.t, t) for _, traj in runs[1:]):
        raise ValueError("the runs must share their output times (simulate them with the same t_final and n_points)")
    return runs


def _scene(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """The figure (one row per run) and ``draw(i)``, which puts every run at output index ``i``."""
    from matplotlib.patches import Rectangle

    pole = [2.0 * traj.params.l for _, traj in runs]
    width = [0.8 * traj.params.l for _, traj in runs]
    reach = max(pole)
    low = min(float(np.min(traj.x)) for _, traj in runs) - reach - max(width)
    high = max(float(np.max(traj.x)) for _, traj in runs) + reach + max(width)
    h_max = 0.5 * max(width)
    row = 7.4 * (2.3 * reach + h_max) / (high - low) + 0.8  # inches: the axes keep equal scales, plus labels
    fig = agg_figure((8.0, min(0.2 + row * len(runs), 12.0)), dpi=dpi)
    axes = np.atleast_1d(fig.subplots(len(runs), 1, squeeze=False)[:, 0])
    artists = []
    for ax, (label, traj), length, w in zip(axes, runs, pole, width, strict=True):
        h = 0.5 * w
        ax.set_xlim(low, high)
        ax.set_ylim(-1.15 * reach, 1.15 * reach + h)
        ax.set_aspect("equal")
        ax.set_xlabel("cart position x (m)")
        ax.set_yticks([])
        ax.set_title(label, loc="left", fontsize=10)
        ax.axhline(0.0, color="0.4", lw=1.5, zorder=0)  # the track
        ax.axvline(traj.controller.x_ref, color="k", ls=":", lw=0.8, zorder=0)
        cart = Rectangle((0.0, -h / 2), w, h, facecolor="C0", edgecolor="k", zorder=2)
        ax.add_patch(cart)
        (rod,) = ax.plot([], [], color="C3", lw=3, solid_capstyle="round", zorder=3)
        (pivot,) = ax.plot([], [], "o", color="k", ms=4, zorder=4)
        text = ax.text(0.99, 0.95, "", transform=ax.transAxes, ha="right", va="top", family="monospace", fontsize=9)
        artists.append((traj, cart, rod, pivot, text, length, w, h))

    def draw(i: int) -> None:
        for traj, cart, rod, pivot, text, length, w, h in artists:
            x, theta = traj.states[i, 0], traj.states[i, 1]
            cart.set_xy((x - w / 2, -h / 2))
            rod.set_data([x, x + length * np.sin(theta)], [0.0, length * np.cos(theta)])
            pivot.set_data([x], [0.0])
            text.set_text(f"t = {traj.t[i]:6.2f} s\nF = {traj.u[i]:7.1f} N")

    return fig, draw


def save_animation(
    runs: Sequence[tuple[str, Trajectory]], path: str, *, fps: float = 30.0, dpi: float = 80.0
) -> np.ndarray:
    """Write an animation of one or more runs, one row each (track, cart, pole, time and force), as a GIF.

    matplotlib's animation writer ``PillowWriter`` (pillow comes with matplotlib), one draw per frame.

    Parameters
    ----------
    runs : sequence of (str, Trajectory)
        Row titles and runs; the runs must share their output times.
    path : str
        The file to write (a ``.gif``).
    fps : float
        Frames per second; the frames are :func:`animation_frame_times`.
    dpi : float
        Resolution of the frames.

    Returns
    -------
    numpy.ndarray of int
        The output index of each frame written.

    Raises
    ------
    TypeError
        If ``runs`` is not (label, Trajectory) pairs.
    ValueError
        If the runs do not share their output times or the grid is coarser than a frame.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from pendulum import EnergyLQR, simulate
    >>> traj = simulate([0.01, np.pi, 0, 0], 0.5, controller=EnergyLQR(), n_points=51)
    >>> path = os.path.join(tempfile.mkdtemp(), "swingup.gif")
    >>> len(save_animation([("energy-LQR", traj)], path, fps=10.0, dpi=30.0))
    6
    """
    from matplotlib.animation import PillowWriter

    runs = _check_runs(runs)
    frames = animation_frame_times(runs[0][1].t, fps)
    fig, draw = _scene(runs, dpi)
    # The layout is computed once and then frozen: only the cart, the pole and the text move.  The writer's
    # own loop (what FuncAnimation.save runs) draws each frame once; FuncAnimation would draw it three times.
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, path, dpi):
        for i in frames:
            draw(int(i))
            writer.grab_frame()
    return frames


def cart_pole_frame(runs: Sequence[tuple[str, Trajectory]], t: float, *, dpi: float = 100.0) -> Figure:
    """One still frame of :func:`save_animation`: every run at the output time nearest ``t``.

    Parameters
    ----------
    runs : sequence of (str, Trajectory)
        Row titles and runs sharing their output times.
    t : float
        Time of the frame, s, within the runs.
    dpi : float
        Resolution.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        If ``runs`` is not (label, Trajectory) pairs.
    ValueError
        If ``t`` is outside the runs or the runs do not share their output times.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate
    >>> fig = cart_pole_frame([("law (9)", simulate([0.01, np.pi, 0, 0], 2.0))], 1.0)
    >>> fig.axes[0].texts[0].get_text().splitlines()[0]
    't =   1.00 s'
    """
    runs = _check_runs(runs)
    times = runs[0][1].t
    if not (isinstance(t, (int, float)) and times[0] <= t <= times[-1]):
        raise ValueError(f"t must be a time within the runs, {times[0]:g} to {times[-1]:g} s, got {t!r}")
    fig, draw = _scene(runs, dpi)
    draw(int(np.argmin(np.abs(times - t))))
    return fig
