"""Figures of simulated runs (matplotlib, Agg canvas; no pyplot, no display needed)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from pendulum._figure import agg_figure
from pendulum.errors import InputError
from pendulum.simulation import Trajectory, wrap_angle

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not with the package
    from matplotlib.figure import Figure

__all__ = ["comparison_figure", "response_figure"]


def _wrapped_angle_line(t, theta) -> tuple[np.ndarray, np.ndarray]:
    """``(t, wrap(theta))`` to plot, with a NaN where the wrapped angle jumps by 2 pi, so the line breaks there.

    Examples
    --------
    >>> t, phi = _wrapped_angle_line([0.0, 1.0, 2.0], [3.0, 3.2, 3.4])  # passes pi between 0 and 1 s
    >>> t.tolist()[0], bool(np.isnan(phi[1])), np.round(phi[[0, 2, 3]], 2).tolist()
    (0.0, True, [3.0, -3.08, -2.88])
    """
    t, phi = np.asarray(t, dtype=float), wrap_angle(np.asarray(theta, dtype=float))
    jumps = np.flatnonzero(np.abs(np.diff(phi)) > math.pi) + 1
    return np.insert(t, jumps, np.nan), np.insert(phi, jumps, np.nan)


def _upright_axis(ax, *, legend: bool = True) -> None:
    """The angle axis from -pi to pi, in quarter turns, with upright (0) dotted and labelled."""
    ax.axhline(0.0, color="k", ls=":", lw=0.8, label="upright, θ = 0")
    ax.set_ylim(-math.pi, math.pi)
    ax.set_yticks([-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi], ["−π", "−π/2", "0", "π/2", "π"])
    if legend:
        ax.legend(loc="best", fontsize=8)


def response_figure(traj: Trajectory, title: str | None = None) -> Figure:
    """The paper's 4-panel response figure (as Figs. 2 and 3): x, theta, xdot, thetadot versus time.

    Panels: (a) cart position with the command ``x_ref`` dashed, (b) pendulum
    angle wrapped into [-pi, pi) (upright at 0, dotted; the line breaks where
    the angle passes the hanging position and wraps), (c) cart velocity,
    (d) angular velocity.

    Parameters
    ----------
    traj : Trajectory
        A simulated run.
    title : str, optional
        Figure title (default: the gains and x_ref).

    Returns
    -------
    matplotlib.figure.Figure
        Attached to an Agg canvas; save it with ``fig.savefig(path)``.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate
    >>> fig = response_figure(simulate([0.01, np.pi, 0, 0], 5.0))
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['cart position x (m)', 'pendulum angle θ (rad)', 'cart velocity ẋ (m/s)', 'angular velocity θ̇ (rad/s)']
    """
    fig = agg_figure((10, 7))
    axes = fig.subplots(2, 2, sharex=True)
    c = traj.controller
    panels = [
        (axes[0, 0], traj.x, "cart position x (m)", "(a) carrier's position"),
        (axes[0, 1], None, "pendulum angle θ (rad)", "(b) pendulum's angle"),
        (axes[1, 0], traj.xdot, "cart velocity ẋ (m/s)", "(c) carrier's velocity"),
        (axes[1, 1], traj.thetadot, "angular velocity θ̇ (rad/s)", "(d) pendulum's angular velocity"),
    ]
    for ax, values, label, name in panels:
        ax.plot(*((traj.t, values) if values is not None else _wrapped_angle_line(traj.t, traj.theta)), lw=1.2)
        ax.set_ylabel(label)
        ax.set_title(name, loc="left", fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    axes[0, 0].axhline(c.x_ref, color="k", ls="--", lw=0.8, label=f"x_ref = {c.x_ref:g} m")
    axes[0, 0].legend(loc="best", fontsize=8)
    _upright_axis(axes[0, 1])
    gains = ", ".join(f"{name}={value:g}" for name, value in zip(c.gain_names, c.vector(), strict=True))
    fig.suptitle(title or f"{c.name}: {gains}, x_ref={c.x_ref:g} m ({traj.method})")
    return fig


def comparison_figure(runs: Sequence[tuple[str, Trajectory]], title: str | None = None) -> Figure:
    """Several runs overlaid in the 4-panel layout of :func:`response_figure`.

    Each controller (by ``controller.name``) gets a colour; its first run is
    drawn solid, its second dashed, and so on, so that two controllers on two
    cases read as colour = controller, line style = case.  Each command
    ``x_ref`` is drawn as a thin dotted line in panel (a).

    Parameters
    ----------
    runs : sequence of (str, Trajectory)
        The legend label and the run, in drawing order.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Attached to an Agg canvas.

    Raises
    ------
    ValueError
        If ``runs`` is empty.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import EnergyLQR, Unified, simulate
    >>> x0 = [0.01, np.pi, 0, 0]
    >>> runs = [(c.name, simulate(x0, 3.0, controller=c)) for c in (Unified(), EnergyLQR())]
    >>> fig = comparison_figure(runs)
    >>> [line.get_label() for line in fig.axes[0].get_lines()[:2]]
    ['unified', 'energy_lqr']
    """
    runs = list(runs)
    if not runs:
        raise InputError("runs must hold at least one (label, Trajectory) pair")
    fig = agg_figure((11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    panels = [
        (axes[0, 0], 0, "cart position x (m)", "(a) carrier's position"),
        (axes[0, 1], 1, "pendulum angle θ (rad)", "(b) pendulum's angle"),
        (axes[1, 0], 2, "cart velocity ẋ (m/s)", "(c) carrier's velocity"),
        (axes[1, 1], 3, "angular velocity θ̇ (rad/s)", "(d) pendulum's angular velocity"),
    ]
    colours: dict[str, str] = {}
    seen: dict[str, int] = {}
    styles = ("-", "--", ":", "-.")
    for label, traj in runs:
        name = traj.controller.name
        colour = colours.setdefault(name, f"C{len(colours)}")
        style = styles[seen.get(name, 0) % len(styles)]
        seen[name] = seen.get(name, 0) + 1
        for ax, column, _, _ in panels:
            t, values = (traj.t, traj.states[:, column]) if column != 1 else _wrapped_angle_line(traj.t, traj.theta)
            ax.plot(t, values, color=colour, ls=style, lw=1.2, label=label)
    for ax, _, ylabel, name in panels:
        ax.set_ylabel(ylabel)
        ax.set_title(name, loc="left", fontsize=10)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    _upright_axis(axes[0, 1])
    for x_ref in sorted({float(traj.controller.x_ref) for _, traj in runs}):
        axes[0, 0].axhline(x_ref, color="k", ls=":", lw=0.8)
    axes[0, 0].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    return fig
