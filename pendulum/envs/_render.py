"""``render_mode="rgb_array"``: the still frames of the package's animations, drawn at the current state.

Each frame is :func:`pendulum.paper.cart_pole_frame` (the scene of
:func:`pendulum.paper.save_animation`: track, cart, the pole as the plant's rod of
length ``2 l``, the time and the force) of a three-sample run: the current state, and
two samples at the track's ends that only set the view, so that it spans the track.
"""

from __future__ import annotations

import numpy as np

from pendulum.model import Params
from pendulum.paper import cart_pole_frame
from pendulum.simulation import Trajectory

__all__ = ["Renderer"]


class Renderer:
    """Draws the cart-pole at a state into an RGB array (matplotlib, Agg; 640 x 217 pixels at dpi 80).

    Parameters
    ----------
    params : Params
        The plant (the pole is drawn ``2 l`` long).
    x_max : float
        Half-length of the track, m: the view spans it.
    controller : Controller
        The controller the scene marks the command ``x_ref`` of (the held force: x_ref = 0).
    label : str
        Title of the frame.
    dpi : float
        Resolution.

    Examples
    --------
    >>> from pendulum.envs._task import HELD_FORCE
    >>> frame = Renderer(Params(), 2.4, HELD_FORCE, "swing-up").frame(np.array([0.0, 3.1, 0, 0]), 0.0, 0.0)
    >>> frame.shape, frame.dtype
    ((217, 640, 3), dtype('uint8'))
    """

    def __init__(self, params: Params, x_max: float, controller, label: str, dpi: float = 80.0) -> None:
        self._params, self._controller, self._label, self._dpi = params, controller, label, dpi
        self._ends = np.array([[-x_max, 0.0, 0.0, 0.0], [x_max, 0.0, 0.0, 0.0]])

    def frame(self, state: np.ndarray, t: float, force: float) -> np.ndarray:
        """The (H, W, 3) uint8 picture of the cart-pole at ``state`` (time ``t``, s; force ``force``, N)."""
        run = Trajectory(
            t=t + np.arange(3.0),
            states=np.vstack([state, self._ends]),
            u=np.array([force, 0.0, 0.0]),
            params=self._params,
            controller=self._controller,
            method="dop853",
        )
        fig = cart_pole_frame([(self._label, run)], float(run.t[0]), dpi=self._dpi)
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
