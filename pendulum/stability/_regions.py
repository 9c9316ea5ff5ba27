"""Figures of the admissible gain region: 2-D slices and the upright root locus (Agg canvas, no pyplot).

The boundary curves are the zero sets of the Routh-Hurwitz conditions (the
emitted ``charpoly_<law>_up`` coefficients a1..a4 and the Hurwitz
determinants Delta2, Delta3 of :mod:`pendulum.stability._hurwitz` on them),
evaluated on the grid; beneath them, the verdict of the eigenvalues of the
generated Jacobians is shaded.  The two are
computed independently, so a reader sees them agree.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pendulum._figure import agg_figure
from pendulum.errors import InputError
from pendulum.model import Controller, Params, Unified, check_controller, check_params
from pendulum.stability._admissible import admissible_intervals
from pendulum.stability._hurwitz import quartic_determinants
from pendulum.stability._linearization import coefficient_rows, eigenvalues, emitted_name

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not with the package
    from matplotlib.figure import Figure

__all__ = ["GAIN_UNITS", "MAX_RESOLUTION", "region_figure", "rootlocus_figure", "slice_grid"]

#: Most grid points per axis of a region slice (the grid holds resolution^2 gain sets).
MAX_RESOLUTION = 2001

#: Units of the gains of law (9), for axis labels.
GAIN_UNITS = {"k1": "N/m", "k2": "N", "k3": "N s/m", "k4": "N s/rad"}

_DEFAULT_SPAN = {"k1": (-2.0, 20.0), "k2": (-30.0, 300.0), "k3": (-2.0, 20.0), "k4": (-15.0, 150.0)}
_PAPER = Unified()
_CONDITION_STYLE = {
    "a1": "tab:blue",
    "a2": "tab:orange",
    "a3": "tab:green",
    "a4": "tab:purple",
    "Delta2": "tab:gray",
    "Delta3": "tab:red",
}


def _gain(name: str, controller: Controller) -> int:
    if name not in GAIN_UNITS or name not in controller.gain_names:
        raise InputError(f"gain must be one of {', '.join(GAIN_UNITS)}, got {name!r}")
    return controller.gain_names.index(name)


def _span(name: str, given) -> tuple[float, float]:
    low, high = _DEFAULT_SPAN[name] if given is None else (float(given[0]), float(given[1]))
    if not (np.isfinite(low) and np.isfinite(high) and low < high):
        raise InputError(f"range of {name} needs finite low < high, got ({low}, {high})")
    with np.errstate(over="ignore"):
        width = np.float64(high) - low
    if not np.isfinite(width):
        raise InputError(f"range of {name} ({low:g}, {high:g}) is too wide for float64")
    return low, high


def slice_grid(
    x: str, y: str, *, controller: Controller = Unified(), x_range=None, y_range=None, resolution: int = 241
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid of gains for a 2-D slice: axes values and the (ny, nx, 6) gain array.

    Parameters
    ----------
    x, y : {"k1", "k2", "k3", "k4"}
        The gains on the horizontal and vertical axes (different).
    controller : Controller
        Values of the other gains (law (9) by default).
    x_range, y_range : (float, float), optional
        Axis limits; defaults span the paper's design with a margin below zero.
    resolution : int
        Grid points per axis (3 <= resolution <= :data:`MAX_RESOLUTION`).

    Returns
    -------
    xs : numpy.ndarray, shape (nx,)
    ys : numpy.ndarray, shape (ny,)
    gains : numpy.ndarray, shape (ny, nx, k)

    Raises
    ------
    TypeError
        If ``controller`` is not a controller.
    ValueError
        For unknown or equal gain names, bad ranges or resolution.

    Examples
    --------
    >>> xs, ys, gains = slice_grid("k2", "k4", resolution=5)
    >>> gains.shape, float(gains[0, 0, 0])
    ((5, 5, 6), 2.0)
    """
    controller = check_controller(controller)
    ix, iy = _gain(x, controller), _gain(y, controller)
    if ix == iy:
        raise InputError(f"x and y must be different gains, got {x!r} twice")
    if (
        isinstance(resolution, bool)
        or not isinstance(resolution, (int, np.integer))
        or not 3 <= resolution <= MAX_RESOLUTION
    ):
        raise InputError(f"resolution must be an integer from 3 to {MAX_RESOLUTION}, got {resolution!r}")
    xs, ys = np.linspace(*_span(x, x_range), resolution), np.linspace(*_span(y, y_range), resolution)
    gains = np.tile(controller.vector(), (resolution, resolution, 1))
    gains[:, :, ix], gains[:, :, iy] = xs[None, :], ys[:, None]
    return xs, ys, gains


def _conditions(emitted: str, gains: np.ndarray, params: np.ndarray) -> dict[str, np.ndarray]:
    """The upright Routh-Hurwitz conditions (each meaning > 0) on a (..., k) gain array."""
    flat = np.ascontiguousarray(gains.reshape(-1, gains.shape[-1]).T)
    a = coefficient_rows(emitted, "up", flat, params)
    deltas = quartic_determinants(*a[1:5])
    values = {f"a{i}": a[i] for i in range(1, 5)} | {"Delta2": deltas[1], "Delta3": deltas[2]}
    return {k: np.broadcast_to(v, flat.shape[1]).reshape(gains.shape[:-1]) for k, v in values.items()}


def _verdict_by_eigenvalues(gains: np.ndarray, params: Params, controller: Controller) -> np.ndarray:
    flat = gains.reshape(-1, gains.shape[-1])
    up = eigenvalues("up", params=params, controller=controller, gains=flat).real.max(axis=1)
    down = eigenvalues("down", params=params, controller=controller, gains=flat).real.max(axis=1)
    return ((up < 0) & (down > 0)).reshape(gains.shape[:-1])


def _label(name: str) -> str:
    return f"{name} ({GAIN_UNITS[name]})"


def region_figure(
    x: str = "k2",
    y: str = "k4",
    *,
    params: Params = Params(),
    controller: Controller = Unified(),
    x_range=None,
    y_range=None,
    resolution: int = 241,
) -> Figure:
    """A 2-D slice of gain space: eigenvalue verdict shaded, exact Routh-Hurwitz boundaries drawn.

    Shaded: gains for which the eigenvalues of the generated Jacobians give a
    stable upright and an unstable hanging equilibrium.  Curves: the zero set
    of each emitted condition (a1..a4, Delta2, Delta3 > 0); the region is
    bounded by them.  The paper's gains are marked with a star.

    Parameters
    ----------
    x, y : {"k1", "k2", "k3", "k4"}
        Gains on the axes.
    params : Params
        The plant.
    controller : Controller
        The other gains (default: the paper's law (9)).
    x_range, y_range : (float, float), optional
        Axis limits (see :func:`slice_grid`).
    resolution : int
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
        On an Agg canvas; each boundary is a contour set whose ``gid`` is the
        condition's name, and ``axes[0].images[0]`` holds the shaded verdict.

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.
    ValueError
        As for :func:`slice_grid`, or for a controller without an emitted analysis.

    Examples
    --------
    >>> fig = region_figure(resolution=41)
    >>> fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()
    ('k2 (N)', 'k4 (N s/rad)')
    """
    params, controller = check_params(params), check_controller(controller)
    emitted = emitted_name(controller, "region_figure")
    xs, ys, gains = slice_grid(x, y, controller=controller, x_range=x_range, y_range=y_range, resolution=resolution)
    verdict = _verdict_by_eigenvalues(gains, params, controller)
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D

    fig = agg_figure((7.5, 6))
    ax = fig.subplots()
    ax.imshow(
        verdict.astype(float),
        origin="lower",
        aspect="auto",
        extent=(xs[0], xs[-1], ys[0], ys[-1]),
        cmap=ListedColormap(["#f4f4f4", "#b9e3b9"]),
        vmin=0,
        vmax=1,
        interpolation="nearest",
    )
    handles = [Line2D([], [], color="#b9e3b9", lw=8, label="admissible by eigenvalues")]
    X, Y = np.meshgrid(xs, ys)
    for name, value in _conditions(emitted, gains, params.vector()).items():
        if np.all(value > 0) or np.all(value < 0) or np.ptp(value) == 0:
            continue  # no boundary of this condition in the window
        contour = ax.contour(
            X,
            Y,
            value,
            levels=[0.0],
            colors=_CONDITION_STYLE[name],
            linewidths=1.4,
            linestyles="--" if name == "Delta2" else "-",
        )
        contour.set_gid(name)
        handles.append(
            Line2D([], [], color=_CONDITION_STYLE[name], ls="--" if name == "Delta2" else "-", label=f"{name} = 0")
        )
    px, py = getattr(_PAPER, x), getattr(_PAPER, y)
    others = [g for g in GAIN_UNITS if g not in (x, y)]
    values = dict(zip(controller.gain_names, controller.vector(), strict=True))
    in_slice = all(values[g] == getattr(_PAPER, g) for g in others)
    ax.plot(px, py, marker="*", ms=14, color="k", ls="none")
    handles.append(
        Line2D(
            [],
            [],
            marker="*",
            ms=12,
            color="k",
            ls="none",
            label="paper's gains" + ("" if in_slice else " (projected; other gains differ)"),
        )
    )
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    fixed = ", ".join(f"{g} = {values[g]:g}" for g in others)
    plant = ", ".join(f"{k}={v:g}" for k, v in zip(("M", "m", "l", "g", "β", "J"), params.vector(), strict=True))
    ax.set_title(f"Admissible gains (up stable, down unstable), {fixed}\n{plant}", fontsize=10)
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    return fig


def rootlocus_figure(
    gain: str = "k2", values=None, *, params: Params = Params(), controller: Controller = Unified()
) -> Figure:
    """Root locus of the upright equilibrium as one gain varies, with its spectral abscissa.

    Left: the four eigenvalues of the upright linearisation for each value,
    coloured by the gain (real axis symlog, so the fast pole and the slow ones
    both show), the ones at the given controller marked.  Right: the largest
    real part versus the gain, with the admissible intervals
    (:func:`pendulum.admissible_intervals`) shaded; it crosses zero at their ends.

    Parameters
    ----------
    gain : {"k1", "k2", "k3", "k4"}
        The gain that varies.
    values : array_like, optional
        Its values (default: 600 points across the default span).
    params : Params
        The plant.
    controller : Controller
        The other gains, and the marked point.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.
    ValueError
        For an unknown gain or non-finite values.

    Examples
    --------
    >>> fig = rootlocus_figure(gain="k4", values=np.linspace(1, 200, 50))
    >>> fig.axes[1].get_xlabel()
    'k4 (N s/rad)'
    """
    params, controller = check_params(params), check_controller(controller)
    column = _gain(gain, controller)
    values = np.linspace(*_DEFAULT_SPAN[gain], 600) if values is None else np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2 or not np.all(np.isfinite(values)):
        raise InputError("values must be a 1-D array of at least two finite numbers")
    gains = np.tile(controller.vector(), (values.size, 1))
    gains[:, column] = values
    eig = eigenvalues("up", params=params, controller=controller, gains=gains)
    fig = agg_figure((12, 5))
    locus, abscissa = fig.subplots(1, 2, width_ratios=(1.3, 1))
    points = locus.scatter(eig.real.ravel(), eig.imag.ravel(), c=np.repeat(values, 4), s=4, cmap="viridis")
    fig.colorbar(points, ax=locus, label=_label(gain))
    here = eigenvalues("up", params=params, controller=controller)
    current = float(controller.vector()[column])
    locus.plot(here.real, here.imag, "kx", ms=9, mew=2, label=f"{gain} = {current:g}")
    locus.axvline(0.0, color="k", lw=0.8)
    locus.set_xscale("symlog", linthresh=1.0)
    locus.set_xlabel("Re s (1/s)")
    locus.set_ylabel("Im s (rad/s)")
    locus.set_title(f"Upright root locus as {gain} varies", fontsize=10)
    locus.legend(loc="best", fontsize=8)
    locus.grid(alpha=0.3)
    abscissa.plot(values, eig.real.max(axis=1), color="k", lw=1.2)
    for lo, hi in admissible_intervals(gain, params=params, controller=controller):
        abscissa.axvspan(max(lo, values.min()), min(hi, values.max()), color="#b9e3b9", label="admissible")
    abscissa.axhline(0.0, color="k", lw=0.8)
    abscissa.axvline(current, color="k", ls=":", lw=1)
    abscissa.set_xlabel(_label(gain))
    abscissa.set_ylabel("max Re s (1/s)")
    abscissa.set_title("Largest real part of the upright eigenvalues", fontsize=10)
    abscissa.grid(alpha=0.3)
    return fig
