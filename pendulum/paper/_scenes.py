"""What an animation frame shows, plant by plant: one scene function per plant kind, in :data:`SCENES`.

A scene is ``scene(runs, dpi) -> (figure, draw)``: it builds the figure once (one row per run) and
returns ``draw(i)``, which moves every artist to output index ``i`` of the runs.  The animation
(:func:`pendulum.paper.save_animation`) and its still frame (:func:`pendulum.paper.cart_pole_frame`) take
the scene of the runs' plant from :data:`SCENES`, keyed by :attr:`pendulum.Plant.name`; a plant with no
entry (a plant of your own, :func:`pendulum.load_plant`) is drawn by :func:`generic_scene`, its coordinates
traced against time.  To draw a plant as a mechanism, write one scene function and add one entry to
:data:`SCENES`.

A scene reads the plant's geometry parameters by name (``l``, ``L1``, ``L_r``, ...): it is the one place
outside a plant's specification (derive/plants/) that does, because a drawing needs lengths that the
generated dynamics do not expose.  Every rod is drawn as the uniform rod of its plant's defaults: twice
its pivot-to-centre-of-mass length (the cart-pole's pole ``2 l``, the double cart-pole's link 2 ``2 l2``,
the Furuta pendulum ``2 l_p``); link 1 of the double cart-pole is drawn to its joint, ``L1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pendulum._figure import agg_figure
from pendulum.simulation import Trajectory

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not with the package
    from matplotlib.figure import Figure

__all__ = ["SCENES", "Scene", "cart_pole_scene", "double_cart_pole_scene", "furuta_scene", "generic_scene", "scene_of"]

#: ``scene(runs, dpi) -> (figure, draw)``; ``draw(i)`` puts every run at output index ``i``.
Scene = Callable[[list[tuple[str, Trajectory]], float], tuple["Figure", Callable[[int], None]]]


def _status_text(t: float, name: str, value: float, unit: str, spec: str) -> str:
    """The time and the input, as every scene shows them in its top right corner."""
    return f"t = {t:6.2f} s\n{name} = {value:{spec}} {unit}"


def cart_pole_scene(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """The cart-pole: the cart on its track, the pole (``2 l`` long), the command ``x_ref``, the time and force."""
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
        _track_axes(ax, label, traj, (low, high), (-1.15 * reach, 1.15 * reach + h))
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


def double_cart_pole_scene(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """The double cart-pole, drawn as the cart-pole: the cart, link 1 to the joint (``L1``), link 2 (``2 l2``).

    The state is ``[x, theta1, theta2, ...]``, absolute angles from upright: the joint is at
    ``(x + L1 sin(theta1), L1 cos(theta1))`` and link 2's tip at ``joint + 2 l2 (sin(theta2), cos(theta2))``.
    The track's ends ``x = +-x_max`` are drawn where the run had a track limit; a dotted line marks ``x_ref``.
    Each row's lines are, in order: link 1, link 2, the pivot and the joint (markers).
    """
    from matplotlib.patches import Rectangle

    lengths = [(traj.params.L1, 2.0 * traj.params.l2) for _, traj in runs]
    width = [0.4 * first for first, _ in lengths]
    reach = max(first + second for first, second in lengths)
    low = min(float(np.min(traj.states[:, 0])) for _, traj in runs) - reach - max(width)
    high = max(float(np.max(traj.states[:, 0])) for _, traj in runs) + reach + max(width)
    limits = [traj.x_max for _, traj in runs if traj.x_max is not None]
    if limits:  # the track's ends in view
        low, high = min(low, -max(limits) - max(width)), max(high, max(limits) + max(width))
    h_max = 0.5 * max(width)
    row = 7.9 * (2.3 * reach + h_max) / (high - low) + 0.9  # inches: the axes span the width, plus the labels
    fig = agg_figure((8.0, min(0.2 + row * len(runs), 12.0)), dpi=dpi)
    axes = np.atleast_1d(fig.subplots(len(runs), 1, squeeze=False)[:, 0])
    artists = []
    for ax, (label, traj), (first, second), w in zip(axes, runs, lengths, width, strict=True):
        h = 0.5 * w
        _track_axes(ax, label, traj, (low, high), (-1.15 * reach, 1.15 * reach + h))
        if traj.x_max is not None:
            for end in (-traj.x_max, traj.x_max):
                ax.axvline(end, color="0.2", lw=2.0, zorder=1)  # the track's ends
        cart = Rectangle((0.0, -h / 2), w, h, facecolor="C0", edgecolor="k", zorder=2)
        ax.add_patch(cart)
        (link1,) = ax.plot([], [], color="C3", lw=3, solid_capstyle="round", zorder=3)
        (link2,) = ax.plot([], [], color="C1", lw=3, solid_capstyle="round", zorder=3)
        (pivot,) = ax.plot([], [], "o", color="k", ms=4, zorder=4)
        (joint,) = ax.plot([], [], "o", color="k", ms=4, zorder=4)
        text = ax.text(0.99, 0.95, "", transform=ax.transAxes, ha="right", va="top", family="monospace", fontsize=9)
        artists.append((traj, cart, link1, link2, pivot, joint, text, first, second, w, h))

    def draw(i: int) -> None:
        for traj, cart, link1, link2, pivot, joint, text, first, second, w, h in artists:
            x, theta1, theta2 = traj.states[i, 0], traj.states[i, 1], traj.states[i, 2]
            jx, jy = x + first * np.sin(theta1), first * np.cos(theta1)
            cart.set_xy((x - w / 2, -h / 2))
            link1.set_data([x, jx], [0.0, jy])
            link2.set_data([jx, jx + second * np.sin(theta2)], [jy, jy + second * np.cos(theta2)])
            pivot.set_data([x], [0.0])
            joint.set_data([jx], [jy])
            text.set_text(_status_text(traj.t[i], "F", traj.u[i], "N", "7.1f"))

    return fig, draw


def furuta_scene(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """The Furuta pendulum in two views a row: the arm from above, and the pendulum seen along the arm.

    The state is ``[phi, theta, ...]``: the arm angle about the upward vertical, the pendulum angle from
    upright.  The pendulum's tip (the rod is ``2 l_p`` long) is at ``(L_r cos(phi) + 2 l_p sin(theta) sin(phi),
    L_r sin(phi) - 2 l_p sin(theta) cos(phi), 2 l_p cos(theta))``.

    - Top view (left), the horizontal plane seen from above: the arm from the motor axis (the origin) to the
      pivot ``L_r (cos(phi), sin(phi))``, and the pendulum's shadow from the pivot to the tip's ``(x, y)``; the
      circle the pivot travels on, and the arm's limits ``phi = +-x_max`` (a run's track limit) as rays.
    - Side view (right), seen from the motor axis looking out along the arm: the pendulum swings in this
      plane from the pivot (the origin) to ``(2 l_p sin(theta), 2 l_p cos(theta))``, horizontal to the right
      of the arm (the direction ``(sin(phi), -cos(phi))``), vertical up.

    Each row's lines are, in order: the top view's arm, pendulum and pivot; the side view's pendulum and pivot.
    """
    reach = max(traj.params.L_r + 2.0 * traj.params.l_p for _, traj in runs)
    swing = max(2.0 * traj.params.l_p for _, traj in runs)
    fig = agg_figure((8.0, min(0.6 + 3.9 * len(runs), 12.0)), dpi=dpi)
    grid = fig.subplots(len(runs), 2, squeeze=False)
    circle = np.linspace(0.0, 2.0 * np.pi, 121)
    artists = []
    for (top, side), (label, traj) in zip(grid, runs, strict=True):
        arm, rod = traj.params.L_r, 2.0 * traj.params.l_p
        top.set_xlim(-1.15 * reach, 1.15 * reach)
        top.set_ylim(-1.15 * reach, 1.15 * reach)
        top.set_aspect("equal")
        top.set_xlabel("x (m)")
        top.set_ylabel("y (m)")
        top.set_title(f"{label}: from above", loc="left", fontsize=10)
        top.plot(arm * np.cos(circle), arm * np.sin(circle), color="0.75", lw=0.8, zorder=0)  # the pivot's path
        if traj.x_max is not None and traj.x_max < np.pi:
            for end in (-traj.x_max, traj.x_max):
                top.plot([0.0, reach * np.cos(end)], [0.0, reach * np.sin(end)], color="0.2", lw=1.5, zorder=1)
        top.plot([0.0], [0.0], "s", color="0.3", ms=6, zorder=1)  # the motor axis
        (arm_line,) = top.plot([], [], color="C0", lw=4, solid_capstyle="round", zorder=2)
        (shadow,) = top.plot([], [], color="C3", lw=3, solid_capstyle="round", zorder=3)
        (top_pivot,) = top.plot([], [], "o", color="k", ms=4, zorder=4)
        side.set_xlim(-1.15 * swing, 1.15 * swing)
        side.set_ylim(-1.15 * swing, 1.15 * swing)
        side.set_aspect("equal")
        side.set_xlabel("along the swing (m)")
        side.set_ylabel("height (m)")
        side.set_title("along the arm", loc="left", fontsize=10)
        side.axhline(0.0, color="0.75", lw=0.8, zorder=0)
        (pendulum,) = side.plot([], [], color="C3", lw=3, solid_capstyle="round", zorder=3)
        (side_pivot,) = side.plot([], [], "o", color="k", ms=4, zorder=4)
        text = side.text(0.99, 0.97, "", transform=side.transAxes, ha="right", va="top", family="monospace", fontsize=9)
        artists.append((traj, arm_line, shadow, top_pivot, pendulum, side_pivot, text, arm, rod))

    def draw(i: int) -> None:
        for traj, arm_line, shadow, top_pivot, pendulum, side_pivot, text, arm, rod in artists:
            phi, theta = traj.states[i, 0], traj.states[i, 1]
            px, py = arm * np.cos(phi), arm * np.sin(phi)
            across = rod * np.sin(theta)  # the tip's distance from the pivot along (sin(phi), -cos(phi))
            arm_line.set_data([0.0, px], [0.0, py])
            shadow.set_data([px, px + across * np.sin(phi)], [py, py - across * np.cos(phi)])
            top_pivot.set_data([px], [py])
            pendulum.set_data([0.0, across], [0.0, rod * np.cos(theta)])
            side_pivot.set_data([0.0], [0.0])
            text.set_text(_status_text(traj.t[i], "tau", traj.u[i], "N m", "7.4f"))

    return fig, draw


def generic_scene(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """Any plant without a drawing of its own: its coordinates and its input traced against time.

    Two panels a run: the coordinates (the first half of ``plant.state_names``, angles in rad) and the input
    (``plant.input_name``, in ``plant.input_unit``), each drawn from the start up to the frame's time over a
    time axis that spans the whole run, with a dot at the frame's values.  Each panel's lines are, in order,
    one trace a coordinate (or the input) and then one dot for each.
    """
    owner = runs[0][1].plant
    n = owner.n_states // 2
    names = owner.state_names[:n]
    t0 = float(runs[0][1].t[0])
    t1 = float(runs[0][1].t[-1])
    fig = agg_figure((8.0, min(0.4 + 4.0 * len(runs), 12.0)), dpi=dpi)
    axes = fig.subplots(2 * len(runs), 1, squeeze=False)[:, 0]
    artists = []
    for k, (label, traj) in enumerate(runs):
        top, bottom = axes[2 * k], axes[2 * k + 1]
        series = [(top, traj.states[:, j]) for j in range(n)] + [(bottom, traj.u)]
        for ax in (top, bottom):
            ax.set_xlim(t0, t1 if t1 > t0 else t0 + 1.0)
        for ax, values in ((top, traj.states[:, :n]), (bottom, traj.u)):
            finite = values[np.isfinite(values)]
            low, high = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
            margin = 0.08 * (high - low) if high > low else max(abs(high), 1.0) * 0.1
            ax.set_ylim(low - margin, high + margin)
        top.set_ylabel("coordinates")
        top.set_title(label, loc="left", fontsize=10)
        bottom.set_ylabel(f"{owner.input_name} ({owner.input_unit})")
        bottom.set_xlabel("time t (s)")
        labels = [f"{name} (rad)" if name in owner.angles else name for name in names]
        traces = [top.plot([], [], color=f"C{j}", lw=1.5, label=name)[0] for j, name in enumerate(labels)]
        traces.append(bottom.plot([], [], color="k", lw=1.5)[0])
        dots = [
            ax.plot([], [], "o", color=line.get_color(), ms=4)[0] for (ax, _), line in zip(series, traces, strict=True)
        ]
        top.legend(loc="upper left", fontsize=8, ncol=n)
        text = top.text(0.99, 0.95, "", transform=top.transAxes, ha="right", va="top", family="monospace", fontsize=9)
        artists.append((traj, [values for _, values in series], traces, dots, text))

    def draw(i: int) -> None:
        for traj, values, traces, dots, text in artists:
            t = traj.t[: i + 1]
            for column, trace, dot in zip(values, traces, dots, strict=True):
                trace.set_data(t, column[: i + 1])
                dot.set_data([traj.t[i]], [column[i]])
            text.set_text(_status_text(traj.t[i], owner.input_name, traj.u[i], owner.input_unit, "9.4g"))

    return fig, draw


#: The scene of each plant, by :attr:`pendulum.Plant.name`; plants not listed get :func:`generic_scene`.
SCENES: dict[str, Scene] = {
    "cartpole": cart_pole_scene,
    "double_cartpole": double_cart_pole_scene,
    "furuta": furuta_scene,
}


def scene_of(runs: list[tuple[str, Trajectory]], dpi: float) -> tuple[Figure, Callable[[int], None]]:
    """The figure and ``draw`` of the runs' plant's scene (:data:`SCENES`, else :func:`generic_scene`)."""
    return SCENES.get(runs[0][1].plant.name, generic_scene)(runs, dpi)


def _track_axes(ax, label: str, traj, xlim: tuple[float, float], ylim: tuple[float, float]) -> None:
    """A cart's row: equal scales, the track along y = 0 and the command x_ref dotted (cart-pole, double)."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel("cart position x (m)")
    ax.set_yticks([])
    ax.set_title(label, loc="left", fontsize=10)
    ax.axhline(0.0, color="0.4", lw=1.5, zorder=0)  # the track
    ax.axvline(traj.controller.x_ref, color="k", ls=":", lw=0.8, zorder=0)
