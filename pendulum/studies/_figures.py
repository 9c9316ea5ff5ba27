"""Figures of study Datasets (matplotlib, Agg canvas; no pyplot), one function per figure.

Each study's registry entry names its figure; :func:`pendulum.studies.plot_study` picks it by
``attrs["study"]``.
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING

import numpy as np

from pendulum._figure import agg_figure
from pendulum.errors import InputError

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["basin_figure", "limits_figure", "robustness_figure"]

#: Statuses in the order of the basin's colour map, and their colours.
STATUS_COLOURS = {
    "converged": "#2ca02c",
    "unsettled": "#ffdd57",
    "diverged": "#d62728",
    "non-finite": "#000000",
    "failed": "#7f7f7f",
    "off-track": "#9467bd",
}

#: Axis labels (with units) of the coordinates a cart-pole study sweeps (another plant's: :func:`_label`).
LABELS = {
    "x0": "initial cart position x₀ (m)",
    "theta0": "initial angle θ₀ (rad)",
    "xdot0": "initial cart velocity ẋ₀ (m/s)",
    "thetadot0": "initial angular velocity θ̇₀ (rad/s)",
    "M": "cart mass M (kg)",
    "m": "pendulum mass m (kg)",
    "l": "pivot to centre of mass l (m)",
    "beta": "cart friction β (N s/m)",
    "J": "pendulum inertia J (kg m²)",
    "u_max": "force limit u_max (N)",
    "x_max": "track half-length x_max (m)",
}


def _is_cartpole(dataset) -> bool:
    """Whether the Dataset is of the cart-pole (a Dataset saved before other plants had studies is)."""
    return dataset.attrs.get("plant_name", "cartpole") == "cartpole"


def _label(dataset, name: str) -> str:
    """The axis label of coordinate ``name``: :data:`LABELS` on the cart-pole, else the coordinate's own
    ``long_name`` and ``units`` (:func:`pendulum.studies._plants.coordinate_attrs`)."""
    if _is_cartpole(dataset) and name in LABELS:
        return LABELS[name]
    attrs = dataset[name].attrs if name in dataset.variables else {}
    long_name, units = attrs.get("long_name", name), attrs.get("units")
    text = long_name if name in long_name.split() else f"{long_name} {name}"
    return f"{text} ({units})" if units else text


def _track(dataset) -> str:
    """The name of the plant's track coordinate (``x`` on the cart-pole, or where the plant is not loaded)."""
    if _is_cartpole(dataset):
        return "x"
    from pendulum.model import plant

    try:
        return plant(dataset.attrs["plant_name"]).track
    except InputError:
        return "x"


def _units(dataset, name: str, cartpole: str) -> str:
    """The unit of ``name`` (``u_max``, ``x_max``) in the Dataset, ``cartpole`` where it does not say."""
    if _is_cartpole(dataset) or name not in dataset.variables:
        return cartpole
    return dataset[name].attrs.get("units", cartpole)


def _sample_plane(dataset) -> tuple[str, str]:
    """The (angle, rate) plane a Monte-Carlo basin is projected on: the plant's default plane."""
    if _is_cartpole(dataset):
        return "theta0", "thetadot0"
    from pendulum.model import plant
    from pendulum.studies._plants import default_plane

    try:
        return default_plane(plant(dataset.attrs["plant_name"]))
    except InputError:  # a plant of one's own that is not loaded here: the first two sampled coordinates
        names = [name for name in dataset.coords if name != "sample"]
        return names[0], names[1]


def _require(dataset, studies: tuple[str, ...]) -> str:
    study = dataset.attrs.get("study")
    if study not in studies:
        raise InputError(f"expected a Dataset of study {' or '.join(studies)}, got study {study!r}")
    return study


def _status_image(ax, dataset, xname: str, yname: str):
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    names = list(STATUS_COLOURS)
    codes = np.vectorize(names.index)(dataset.status.transpose(yname, xname).values)
    cmap = ListedColormap(list(STATUS_COLOURS.values()))
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, cmap.N)
    ax.pcolormesh(dataset[xname].values, dataset[yname].values, codes, cmap=cmap, norm=norm, shading="nearest")
    present = [n for n in names if (dataset.status.values == n).any()]
    ax.legend(
        handles=[Patch(color=STATUS_COLOURS[n], label=n) for n in present],
        loc="upper right", fontsize=8, framealpha=0.8,
    )  # fmt: skip


def _mark_paper_start(ax, dataset, xname: str, yname: str) -> bool:
    """Mark theta0 = +-pi, thetadot0 = 0 (hanging; the paper's case 1 is this with x0 = 0.01); whether it did.

    The stars stand on the plot's edges (theta0 = +-pi): drawn unclipped, so that they are whole.
    """
    if (xname, yname) != ("theta0", "thetadot0") or not _is_cartpole(dataset):
        return False
    marked = False
    for theta in (-math.pi, math.pi):
        if dataset.theta0.min() <= theta <= dataset.theta0.max():
            ax.plot([theta], [0.0], marker="*", ms=14, mec="white", mfc="none", mew=1.5, ls="none", clip_on=False,
                    zorder=5)  # fmt: skip
            marked = True
    return marked


#: The caption of the stars, under the plots (inside them it covered the bottom row of cells).
PAPER_START_CAPTION = "☆ hanging (θ₀ = ±π, θ̇₀ = 0); the paper's case 1 adds x₀ = 0.01 m"


def basin_figure(dataset) -> Figure:
    """The basin: status of every cell (success and the failure kinds) and the swing-up time of successes.

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`pendulum.studies.basin` (a grid) or
        :func:`pendulum.studies.basin_monte_carlo` (then a scatter of the samples
        projected on (theta0, thetadot0)).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the Dataset is not a basin study.

    Examples
    --------
    >>> from pendulum.studies import basin
    >>> from pendulum.studies import RunSettings
    >>> fig = basin_figure(basin(3, settings=RunSettings(t_final=5.0), progress=False))
    >>> [ax.get_xlabel() for ax in fig.axes[:2]]
    ['initial angle θ₀ (rad)', 'initial angle θ₀ (rad)']
    """
    study = _require(dataset, ("basin", "basin_monte_carlo"))
    fig = agg_figure((12, 5))
    left, right = fig.subplots(1, 2)
    if study == "basin":
        xname, yname = json.loads(dataset.attrs["plane"])
        _status_image(left, dataset, xname, yname)
        times = dataset.swing_up_time.where(dataset.success).transpose(yname, xname)
        mesh = right.pcolormesh(dataset[xname].values, dataset[yname].values, times.values, shading="nearest")
        right.set_facecolor("#dddddd")
        if any([_mark_paper_start(ax, dataset, xname, yname) for ax in (left, right)]):
            fig.supxlabel(PAPER_START_CAPTION, fontsize=8)
    else:
        xname, yname = _sample_plane(dataset)
        colours = [STATUS_COLOURS[s] for s in dataset.status.values]
        left.scatter(dataset[xname], dataset[yname], c=colours, s=6)
        ok = dataset.success.values
        mesh = right.scatter(dataset[xname][ok], dataset[yname][ok], c=dataset.swing_up_time[ok], s=6)
    fig.colorbar(mesh, ax=right, label="swing-up time (s)")
    rate = dataset.attrs["success_rate"]
    left.set_title(f"status at t = {dataset.attrs['t_final']:g} s (success {100 * rate:.1f} %)", fontsize=10)
    right.set_title("swing-up time of the successful runs (grey: failure)", fontsize=10)
    for ax in (left, right):
        ax.set_xlabel(_label(dataset, xname))
        ax.set_ylabel(_label(dataset, yname))
    fig.suptitle(_subtitle(dataset), fontsize=10)
    return fig


def _subtitle(dataset) -> str:
    a = dataset.attrs
    limits = []
    if math.isfinite(a.get("u_max", math.inf)) if np.ndim(a.get("u_max", 0)) == 0 else False:
        limits.append(f"|u| ≤ {a['u_max']:g} {_units(dataset, 'u_max', 'N')}")
    if math.isfinite(a.get("x_max", math.inf)) if np.ndim(a.get("x_max", 0)) == 0 else False:
        limits.append(f"|{_track(dataset)}| ≤ {a['x_max']:g} {_units(dataset, 'x_max', 'm')}")
    plant = "" if _is_cartpole(dataset) else f" on {a['plant_name']}"
    return f"{a['study']}{plant}: controller {a['controller']}, {a['integrator']} rtol {a['rtol']:g}" + (
        ", " + ", ".join(limits) if limits else ""
    )


def robustness_figure(dataset, slices: int = 3) -> Figure:
    """Swing-up success over the first and last varied parameter, at a few values of the middle one.

    Cells are green (success) or red (failure); a cross marks "admissible
    but the swing-up fails", a circle "swing-up succeeds but not admissible".
    Parameters varied beyond three are held at their middle grid value.

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`pendulum.studies.robustness` (or the Monte-Carlo variant:
        one scatter of the first two varied parameters).
    slices : int
        How many values of the middle parameter to show (its first, middle and last by default).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the Dataset is not a robustness study.

    Examples
    --------
    >>> from pendulum.studies import robustness
    >>> from pendulum.studies import RunSettings
    >>> fig = robustness_figure(robustness(2, vary=("M", "l"), settings=RunSettings(t_final=5.0), progress=False))
    >>> fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()
    ('cart mass M (kg)', 'pivot to centre of mass l (m)')
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D

    study = _require(dataset, ("robustness", "robustness_monte_carlo"))
    vary = json.loads(dataset.attrs["vary"])
    handles = [
        Line2D([], [], marker="x", color="black", ls="none", label="admissible, swing-up fails"),
        Line2D([], [], marker="o", mfc="none", color="blue", ls="none", label="swing-up succeeds, not admissible"),
    ]
    if study == "robustness_monte_carlo" or len(vary) == 1:
        fig = agg_figure((7, 5))
        ax = fig.subplots()
        xname = vary[0]
        yname = vary[1] if len(vary) > 1 else None
        x = dataset[xname].values.ravel()
        y = dataset[yname].values.ravel() if yname else np.zeros_like(x)
        if yname and study == "robustness":  # a 2-D grid: every cell
            x, y = np.meshgrid(dataset[xname].values, dataset[yname].values, indexing="ij")
            x, y = x.ravel(), y.ravel()
        ok, adm = dataset.success.values.ravel(), dataset.admissible.values.ravel()
        ax.scatter(x, y, c=np.where(ok, "#2ca02c", "#d62728"), s=12)
        ax.plot(x[adm & ~ok], y[adm & ~ok], "kx", ls="none")
        ax.plot(x[ok & ~adm], y[ok & ~adm], "o", mfc="none", color="blue", ls="none")
        ax.set_xlabel(_label(dataset, xname))
        ax.set_ylabel(_label(dataset, yname) if yname else "")
        ax.legend(handles=handles, fontsize=8)
        axes = [ax]
    else:
        xname, yname = vary[0], vary[-1]
        middle = vary[1] if len(vary) > 2 else None
        rest = {name: dataset.sizes[name] // 2 for name in vary[2:-1]}
        base = dataset.isel(rest) if rest else dataset
        if middle is None:
            picks = [None]
        else:
            n = base.sizes[middle]
            picks = sorted({round(k) for k in np.linspace(0, n - 1, min(slices, n))})
        fig = agg_figure((4.5 * len(picks) + 1, 4.5))
        axes = list(np.atleast_1d(fig.subplots(1, len(picks), sharey=True)))
        cmap = ListedColormap(["#d62728", "#2ca02c"])
        for ax, pick in zip(axes, picks, strict=True):
            cut = base if pick is None else base.isel({middle: pick})
            ok = cut.success.transpose(yname, xname).values
            adm = cut.admissible.transpose(yname, xname).values
            X, Y = np.meshgrid(cut[xname].values, cut[yname].values)
            ax.pcolormesh(X, Y, ok.astype(float), cmap=cmap, vmin=0, vmax=1, shading="nearest")
            ax.plot(X[adm & ~ok], Y[adm & ~ok], "kx", ls="none")
            ax.plot(X[ok & ~adm], Y[ok & ~adm], "o", mfc="none", color="blue", ls="none")
            ax.set_xlabel(_label(dataset, xname))
            if pick is not None:
                ax.set_title(f"{middle} = {float(cut[middle]):.3g}", fontsize=10)
        axes[0].set_ylabel(_label(dataset, yname))
        axes[-1].legend(handles=handles, fontsize=8, loc="upper right")
    a = dataset.attrs
    fig.suptitle(
        f"{_subtitle(dataset)}; gains fixed, plant ±{100 * a['spread']:.0f} %: success {100 * a['success_rate']:.1f} %"
        f", admissible {100 * a['admissible_rate']:.1f} % (green: swing-up succeeds)",
        fontsize=10,
    )
    return fig


def limits_figure(dataset) -> Figure:
    """Success, swing-up time and peak cart excursion against the force limit, one curve per track length.

    Panels: (a) success rate of the coarse basin (lines) and swing-up from
    hanging (markers, 1 = success), and where the Dataset holds the optimal
    reference, the least open-loop force on each track (dashed vertical
    lines); (b) swing-up time and (c) peak ``|x|`` of the swing-up from
    hanging, without a track limit (the largest ``x_max``).

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`pendulum.studies.limits`.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the Dataset is not a limits study.

    Examples
    --------
    >>> from pendulum.studies import limits
    >>> from pendulum.studies import RunSettings
    >>> ds = limits([20.0, 400.0], [1.0], shape=2, optimal_horizon=None, settings=RunSettings(t_final=5.0),
    ...             progress=False)
    >>> fig = limits_figure(ds)
    >>> fig.axes[0].get_xlabel()
    'force limit u_max (N)'
    """
    _require(dataset, ("limits",))
    fig = agg_figure((14, 4.5))
    a, b, c = fig.subplots(1, 3, sharex=True)
    u = dataset.u_max.values
    unit, x = _units(dataset, "x_max", "m"), _track(dataset)
    for x_max in dataset.x_max.values:
        label = "no track limit" if math.isinf(x_max) else f"|{x}| ≤ {x_max:g} {unit}"
        cut = dataset.sel(x_max=x_max)
        (line,) = a.plot(u, cut.basin_success_rate.values, "-", label=f"basin, {label}")
        a.plot(u, cut.hanging_success.values.astype(float), "o", color=line.get_color(), mfc="none")
        if "optimal_least_force" in dataset and np.isfinite(cut.optimal_least_force.item()):
            # the least force any input needs on this track (open loop, within the reference's horizon)
            a.axvline(cut.optimal_least_force.item(), color=line.get_color(), ls="--", lw=1)
    widest = dataset.sel(x_max=dataset.x_max.values.max())
    b.plot(u, widest.hanging_swing_up_time.values, "o-")
    c.plot(u, widest.hanging_peak_x.values, "o-")
    reference = ""
    if "optimal_least_force" in dataset:
        reference = f"; dashed: least open-loop force in {dataset.attrs['optimal_horizon']:g} s"
    a.set_ylabel(f"success rate (basin lines; hanging start markers{reference})")
    b.set_ylabel("swing-up time from hanging (s)")
    c.set_ylabel("peak cart excursion max |x| (m)" if _is_cartpole(dataset) else f"peak |{x}| ({unit})")
    a.legend(fontsize=8)
    for ax, name in zip((a, b, c), ("(a)", "(b)", "(c)"), strict=True):
        ax.set_xscale("log")
        ax.set_xlabel(_label(dataset, "u_max"))
        ax.set_title(name, loc="left", fontsize=10)
    fig.suptitle(
        f"limits: controller {dataset.attrs['controller']}, start x0 = {np.round(dataset.attrs['x0'], 3).tolist()}"
        f", basin grid {dataset.attrs['grid']} over {dataset.attrs['plane']}",
        fontsize=10,
    )
    return fig


def optimal_figure(dataset) -> Figure:
    """The least swing-up time and the optimal trajectory's cart excursion against the force limit.

    One curve per track half-length; a cell with no swing-up found is left out of its curve.

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`pendulum.studies.optimal`.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If the Dataset is not an optimal study.

    Examples
    --------
    >>> from pendulum.studies import optimal
    >>> fig = optimal_figure(optimal([20.0, 40.0], [0.5], intervals=30, progress=False))
    >>> fig.axes[0].get_ylabel()
    'least swing-up time (s)'
    """
    _require(dataset, ("optimal",))
    fig = agg_figure((10, 4.5))
    a, b = fig.subplots(1, 2, sharex=True)
    u = dataset.u_max.values
    unit, x = _units(dataset, "x_max", "m"), _track(dataset)
    for x_max in dataset.x_max.values:
        label = "no track limit" if math.isinf(x_max) else f"|{x}| ≤ {x_max:g} {unit}"
        cut = dataset.sel(x_max=x_max)
        a.plot(u, cut.min_time.values, "o-", label=label)
        b.plot(u, cut.peak_x.values, "o-", label=label)
    a.set_ylabel("least swing-up time (s)")
    b.set_ylabel(f"peak |{x}| of the optimal trajectory ({unit})")
    a.legend(fontsize=8)
    for ax, name in zip((a, b), ("(a)", "(b)"), strict=True):
        ax.set_xscale("log")
        ax.set_xlabel(_label(dataset, "u_max"))
        ax.set_title(name, loc="left", fontsize=10)
    fig.suptitle(
        f"optimal: least time from hanging to upright at rest, {dataset.attrs['transcription']} with "
        f"{dataset.attrs['intervals']} intervals, horizon at most {dataset.attrs['t_max']:g} s",
        fontsize=10,
    )
    return fig
