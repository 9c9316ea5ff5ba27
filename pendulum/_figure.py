"""The one way the package makes a matplotlib figure: constrained layout on an Agg canvas, no pyplot."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def agg_figure(figsize: tuple[float, float], dpi: float | None = None) -> Figure:
    """A constrained-layout Figure on its own Agg canvas (matplotlib is imported here, not with the package).

    No pyplot: the figure belongs to no global state, so it is safe in threads and servers, and the
    caller saves it with ``fig.savefig``.

    Parameters
    ----------
    figsize : (float, float)
        Width and height, inches.
    dpi : float, optional
        Dots per inch (default: matplotlib's).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = agg_figure((4.0, 3.0))
    >>> fig.get_size_inches().tolist(), type(fig.canvas).__name__
    ([4.0, 3.0], 'FigureCanvasAgg')
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def state_figure(t, states, plant, inputs, *, input_times=None, title: str | None = None) -> Figure:
    """One panel per state of a plant and one for its input, versus time (any plant's run or trajectory).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times, s.
    states : array_like, shape (N, n)
        The plant's states (``plant.state_names``).
    plant : Plant
        Whose states they are (their names, the input's name and unit).
    inputs : array_like, shape (N,) or (N - 1,)
        The input at each time, or (with ``input_times``) piecewise constant from each of ``input_times``.
    input_times : array_like, optional
        Where each piece of a piecewise-constant input starts (drawn as steps).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> fig = state_figure(np.linspace(0, 1, 5), np.zeros((5, 4)), furuta, np.zeros(5))
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['phi', 'theta', 'phidot', 'thetadot', 'tau (N m)']
    """
    names = plant.state_names
    fig = agg_figure((8, 1.8 * (len(names) + 1)))
    axes = fig.subplots(len(names) + 1, 1, sharex=True)
    for ax, name, column in zip(axes, names, list(zip(*states, strict=True)), strict=False):
        ax.plot(t, column)
        ax.set_ylabel(name)
    if input_times is None:
        axes[-1].plot(t, inputs)
    else:
        axes[-1].step(input_times, inputs, where="post")
    axes[-1].set_ylabel(f"{plant.input_name} ({plant.input_unit})")
    axes[-1].set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    return fig
