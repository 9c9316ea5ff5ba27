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
