"""The Gymnasium environment of one cart-pole: :class:`CartPole`."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from pendulum.envs._render import Renderer
from pendulum.envs._task import (
    DEFAULT_PERIOD,
    DEFAULT_U_MAX,
    DEFAULT_X_MAX,
    HELD_FORCE,
    HeldForce,
    check_task,
    forces_of,
    given_states,
    observe,
    positive,
    start_states,
    swingup_reward,
)
from pendulum.errors import InputError
from pendulum.model import Params

__all__ = ["CartPole", "action_space", "observation_space"]

_LABELS = {"swingup": "pendulum/CartPoleSwingUp-v0", "balance": "pendulum/CartPoleBalance-v0"}


def action_space() -> spaces.Box:
    """The action of one cart: ``a`` in [-1, 1], shape (1,), float64; the force on the cart is ``u = u_max a``.

    Normalised, as Gymnasium's checker and most RL libraries recommend (dm_control's cart-pole
    scales its action in [-1, 1] the same way); the force limit is the environment's ``u_max``.

    Examples
    --------
    >>> action_space()
    Box(-1.0, 1.0, (1,), float64)
    """
    return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)


def observation_space(x_max: float) -> spaces.Box:
    """The observation ``[x, sin(theta), cos(theta), xdot, thetadot]``, float64 (m, -, -, m/s, rad/s).

    ``|x| <= x_max`` (an episode ends on the track's edge), sine and cosine in [-1, 1],
    the velocities unbounded.

    Parameters
    ----------
    x_max : float
        Half-length of the track, m.

    Examples
    --------
    >>> observation_space(2.4).high.tolist()
    [2.4, 1.0, 1.0, inf, inf]
    """
    high = np.array([x_max, 1.0, 1.0, np.inf, np.inf])
    return spaces.Box(-high, high, dtype=np.float64)


class CartPole(gymnasium.Env):
    """The inverted pendulum on a cart of this package as a Gymnasium environment (continuous force).

    Registered as ``pendulum/CartPoleSwingUp-v0`` (``task="swingup"``: start hanging) and
    ``pendulum/CartPoleBalance-v0`` (``task="balance"``: start near upright), each with
    ``max_episode_steps=1000`` (20 s at the default period; ``gymnasium.make`` adds the
    ``TimeLimit`` that truncates).

    - **Plant**: the derived eqs. (1)-(2) (``generated/``), parameters ``params``; state
      ``[x, theta, xdot, thetadot]``, theta = 0 upright, theta continuous (not wrapped).
    - **Action**: ``a`` in [-1, 1] (:func:`action_space`), the force ``u = u_max a`` on the
      cart, held constant over the control period ``period`` (zero-order hold); an action
      outside [-1, 1] is clipped to it, a non-finite one is a ValueError.
    - **Step**: the plant integrated over the period under the held force, DOP853 in compiled C
      (:func:`pendulum.simulation.integrate_adaptive`, rtol = atol = 1e-10).
    - **Observation**: ``[x, sin(theta), cos(theta), xdot, thetadot]``, float64
      (:func:`observation_space`).
    - **Reward**: dm_control's smooth cart-pole reward, in [0, 1], at the state reached
      (:func:`swingup_reward`).
    - **Termination**: the cart reaches the end of the track, ``|x| = x_max``; the step ends
      there (the crossing is located within the period) and the observation is on the edge.
    - **Start**: as dm_control's cart-pole tasks (:func:`start_states`); or
      ``reset(options={"state": [x, theta, xdot, thetadot]})``.
    - **info**: ``"state"`` (the state, theta not wrapped), ``"force"`` (the force of the step, N)
      and ``"t"`` (time since the reset, s).

    Parameters
    ----------
    task : {"swingup", "balance"}
        Where an episode starts.
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns an (H, W, 3) uint8 frame drawn as the
        package's animations are (:func:`pendulum.paper.save_animation`).
    u_max : float
        Force limit, N (> 0; default 20, a lab rig's motor).
    x_max : float
        Half-length of the track, m (> 0; default 2.4, Gymnasium's ``CartPole-v1``; lab rigs
        have +-0.4 to +-1 m).
    period : float
        Control period, s (> 0; default 0.02, 50 Hz).
    params : Params
        The plant (default: the paper's).

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`pendulum.Params`.
    ValueError
        For an unknown task or render mode, or a limit or period that is not positive.
    pendulum.simulation.CompilerError
        If no C compiler is found.

    Examples
    --------
    >>> import gymnasium, pendulum.envs
    >>> env = gymnasium.make("pendulum/CartPoleSwingUp-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, bool(obs[2] < -0.99)  # hanging: cos(theta) near -1
    ((5,), True)
    >>> obs, reward, terminated, truncated, info = env.step(np.array([1.0]))
    >>> info["force"], terminated, truncated
    (20.0, False, False)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": round(1 / DEFAULT_PERIOD)}

    def __init__(
        self,
        task: str = "swingup",
        render_mode: str | None = None,
        *,
        u_max: float = DEFAULT_U_MAX,
        x_max: float = DEFAULT_X_MAX,
        period: float = DEFAULT_PERIOD,
        params: Params = Params(),
    ) -> None:
        self.task = check_task(task)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unknown render_mode {render_mode!r}; expected None or 'rgb_array'")
        self.render_mode = render_mode
        self.u_max = positive("CartPole", "u_max", u_max, "N")
        x_max, period = positive("CartPole", "x_max", x_max, "m"), positive("CartPole", "period", period, "s")
        self._plant = HeldForce(params=params, period=period, x_max=x_max)
        self.params, self.x_max, self.period = self._plant.params, self._plant.x_max, self._plant.period
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.period}
        self.action_space = action_space()
        self.observation_space = observation_space(self.x_max)
        self._state = np.zeros(4)
        self._force = 0.0
        self._t = 0.0
        self._renderer: Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode: the task's random start, or ``options["state"]``.

        Parameters
        ----------
        seed : int, optional
            Seeds the environment's generator (``self.np_random``) first.
        options : dict, optional
            ``{"state": [x, theta, xdot, thetadot]}``: start there (on the track).

        Returns
        -------
        observation : numpy.ndarray, shape (5,)
        info : dict

        Examples
        --------
        >>> env = CartPole()
        >>> obs, info = env.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
        >>> obs.tolist(), info["t"]
        ([0.0, 0.0, 1.0, 0.0, 0.0], 0.0)
        """
        super().reset(seed=seed)
        if options is not None and "state" in options:
            self._state = given_states(options["state"], 1, self.x_max, "CartPole")[0]
        else:
            self._state = start_states(self.task, self.np_random, 1)[0]
        self._force, self._t = 0.0, 0.0
        return observe(self._state), self._info()

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Hold the force ``u_max a`` over one control period.

        Parameters
        ----------
        action : array_like, shape (1,)
            ``a`` in [-1, 1] (clipped to it).

        Returns
        -------
        observation : numpy.ndarray, shape (5,)
        reward : float
        terminated : bool
            The cart reached the end of the track.
        truncated : bool
            Always False here: the time limit is the ``TimeLimit`` wrapper of ``gymnasium.make``.
        info : dict

        Raises
        ------
        ValueError
            If the action is not one finite number.
        pendulum.SimulationError
            If the integration fails.

        Examples
        --------
        >>> env = CartPole(task="balance")
        >>> _ = env.reset(seed=1)
        >>> obs, reward, terminated, truncated, info = env.step([0.0])
        >>> bool(reward > 0.9), terminated
        (True, False)
        """
        actions, forces = forces_of(action, 1, self.u_max, "CartPole")
        final, off_track = self._plant.step(self._state[None, :], forces)
        self._state, self._force, self._t = final[0], float(forces[0]), self._t + self.period
        reward = float(swingup_reward(self._state, actions[0]))
        return observe(self._state), reward, bool(off_track[0]), False, self._info()

    def render(self) -> np.ndarray | None:
        """The current frame as an (H, W, 3) uint8 array with ``render_mode="rgb_array"``; None without a mode.

        Examples
        --------
        >>> env = CartPole(render_mode="rgb_array")
        >>> _ = env.reset(seed=0)
        >>> env.render().shape[2]
        3
        """
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.params, self.x_max, HELD_FORCE, _LABELS[self.task])
        return self._renderer.frame(self._state, self._t, self._force)

    def close(self) -> None:
        """Release the frame's figure (calling it again is harmless)."""
        self._renderer = None

    def _info(self) -> dict:
        return {"state": self._state.copy(), "force": self._force, "t": self._t}
