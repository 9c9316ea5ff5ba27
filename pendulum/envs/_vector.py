"""N cart-poles stepped at once on the compiled batch integrator: :class:`CartPoleVector`."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pendulum.envs._cartpole import _LABELS, action_space, observation_space
from pendulum.envs._render import Renderer
from pendulum.envs._task import (
    DEFAULT_PERIOD,
    DEFAULT_U_MAX,
    DEFAULT_X_MAX,
    HELD_FORCE,
    MAX_EPISODE_STEPS,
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
from pendulum.simulation import available_threads

__all__ = ["CartPoleVector"]


class CartPoleVector(VectorEnv):
    """``num_envs`` copies of :class:`~pendulum.envs.CartPole` stepped together, with next-step autoreset.

    The vector entry point of both registered environments:
    ``gymnasium.make_vec("pendulum/CartPoleSwingUp-v0", num_envs=N, vectorization_mode="vector_entry_point")``.
    One :meth:`step` integrates every copy over the control period in one call of the compiled
    DOP853 (:func:`pendulum.simulation.integrate_adaptive`, each copy its own steps and its
    force, on ``threads`` threads): it equals N steps of :class:`~pendulum.envs.CartPole`
    (the plant, action, observation, reward and termination are the same; see there).

    Autoreset is Gymnasium 1.x's default, ``AutoresetMode.NEXT_STEP``: the step after a copy
    terminates (cart at the track's end) or is truncated (``max_episode_steps`` steps) does not
    integrate that copy; it returns the copy's new start, reward 0, and neither terminated nor
    truncated.  Terminated and truncated may both be true on one step, as under ``gymnasium.make``'s
    ``TimeLimit``.  ``infos`` holds ``"state"`` (N, 4) and ``"force"`` (N,), with the masks
    ``"_state"`` and ``"_force"`` of Gymnasium's vector infos.

    Parameters
    ----------
    num_envs : int
        Number of copies (>= 1).
    task : {"swingup", "balance"}
        Where the episodes start.
    max_episode_steps : int
        Steps of an episode before it is truncated (default 1000).
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns one (H, W, 3) uint8 frame per copy.
    u_max : float
        Force limit, N (> 0; default 20).
    x_max : float
        Half-length of the track, m (> 0; default 2.4).
    period : float
        Control period, s (> 0; default 0.02).
    params : Params
        The plant shared by the copies (default: the paper's).
    threads : int, optional
        Threads of the integration (default: the CPUs available); the results do not depend on it.

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`pendulum.Params`.
    ValueError
        For a bad ``num_envs``, ``max_episode_steps``, ``threads``, task, render mode, limit or period.
    pendulum.simulation.CompilerError
        If no C compiler is found.

    Examples
    --------
    >>> import gymnasium, pendulum.envs
    >>> envs = gymnasium.make_vec("pendulum/CartPoleSwingUp-v0", num_envs=4, vectorization_mode="vector_entry_point")
    >>> obs, infos = envs.reset(seed=0)
    >>> obs.shape, infos["state"].shape
    ((4, 5), (4, 4))
    >>> obs, rewards, terminated, truncated, infos = envs.step(np.ones((4, 1)))
    >>> rewards.shape, terminated.tolist(), infos["force"].tolist()
    ((4,), [False, False, False, False], [20.0, 20.0, 20.0, 20.0])
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": round(1 / DEFAULT_PERIOD),
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        task: str = "swingup",
        max_episode_steps: int = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        *,
        u_max: float = DEFAULT_U_MAX,
        x_max: float = DEFAULT_X_MAX,
        period: float = DEFAULT_PERIOD,
        params: Params = Params(),
        threads: int | None = None,
    ) -> None:
        for name, value in (("num_envs", num_envs), ("max_episode_steps", max_episode_steps), ("threads", threads)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
                raise InputError(f"CartPoleVector.{name} must be a positive integer, got {value!r}")
        self.task = check_task(task)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unknown render_mode {render_mode!r}; expected None or 'rgb_array'")
        self.num_envs, self.max_episode_steps, self.render_mode = int(num_envs), int(max_episode_steps), render_mode
        self.u_max = positive("CartPoleVector", "u_max", u_max, "N")
        x_max, period = (
            positive("CartPoleVector", "x_max", x_max, "m"),
            positive("CartPoleVector", "period", period, "s"),
        )
        threads = available_threads() if threads is None else int(threads)
        self._plant = HeldForce(params=params, period=period, x_max=x_max, threads=threads)
        self.params, self.x_max, self.period = self._plant.params, self._plant.x_max, self._plant.period
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.period}
        self.single_action_space = action_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = observation_space(self.x_max)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._states = np.zeros((self.num_envs, 4))
        self._forces = np.zeros(self.num_envs)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._renderer: Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Start every copy: the task's random starts, or ``options["state"]`` ((4,) or (N, 4)).

        Parameters
        ----------
        seed : int, optional
            Seeds the generator (``self.np_random``) the starts, and the autoresets after them, are drawn from.
        options : dict, optional
            ``{"state": states}``: start there (on the track).

        Returns
        -------
        observations : numpy.ndarray, shape (N, 5)
        infos : dict

        Examples
        --------
        >>> envs = CartPoleVector(2, task="balance")
        >>> obs, infos = envs.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
        >>> obs[:, 2].tolist()
        [1.0, 1.0]
        """
        super().reset(seed=seed)
        if options is not None and "state" in options:
            self._states = given_states(options["state"], self.num_envs, self.x_max, "CartPoleVector")
        else:
            self._states = start_states(self.task, self.np_random, self.num_envs)
        self._forces = np.zeros(self.num_envs)
        self._steps[:] = 0
        self._done[:] = False
        return observe(self._states), self._infos()

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Hold each copy's force ``u_max a`` over one control period (copies done at the last step restart).

        Parameters
        ----------
        actions : array_like, shape (N, 1) or (N,)
            ``a`` in [-1, 1] per copy (clipped to it).

        Returns
        -------
        observations : numpy.ndarray, shape (N, 5)
        rewards : numpy.ndarray, shape (N,)
        terminated, truncated : numpy.ndarray of bool, shape (N,)
        infos : dict

        Raises
        ------
        ValueError
            If the actions are not N finite numbers.
        pendulum.SimulationError
            If an integration fails.

        Examples
        --------
        >>> envs = CartPoleVector(3, max_episode_steps=1)
        >>> _ = envs.reset(seed=0)
        >>> _, _, _, truncated, _ = envs.step(np.zeros(3))
        >>> _, rewards, _, again, _ = envs.step(np.zeros(3))  # the copies restart
        >>> truncated.tolist(), again.tolist(), rewards.tolist()
        ([True, True, True], [False, False, False], [0.0, 0.0, 0.0])
        """
        actions, forces = forces_of(actions, self.num_envs, self.u_max, "CartPoleVector")
        restart, active = self._done, ~self._done
        terminated = np.zeros(self.num_envs, dtype=bool)
        rewards = np.zeros(self.num_envs)
        if active.all():  # (no copy to skip: no gather and scatter)
            self._states, terminated = self._plant.step(self._states, forces)
            self._forces = forces
        elif active.any():
            self._states[active], terminated[active] = self._plant.step(self._states[active], forces[active])
            self._forces[active] = forces[active]
        rewards[active] = swingup_reward(self._states[active], actions[active])
        self._steps[active] += 1
        truncated = active & (self._steps >= self.max_episode_steps)
        if restart.any():
            self._states[restart] = start_states(self.task, self.np_random, int(restart.sum()))
            self._forces[restart] = 0.0
            self._steps[restart] = 0
        self._done = terminated | truncated
        return observe(self._states), rewards, terminated, truncated, self._infos()

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (H, W, 3) uint8 frame per copy with ``render_mode="rgb_array"``; None without a mode.

        Examples
        --------
        >>> envs = CartPoleVector(2, render_mode="rgb_array")
        >>> _ = envs.reset(seed=0)
        >>> len(envs.render())
        2
        """
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.params, self.x_max, HELD_FORCE, _LABELS[self.task])
        t = self._steps * self.period
        return tuple(
            self._renderer.frame(s, float(ti), float(f)) for s, ti, f in zip(self._states, t, self._forces, strict=True)
        )

    def close_extras(self, **kwargs: Any) -> None:
        """Release the frames' figure."""
        self._renderer = None

    def _infos(self) -> dict:
        every = np.ones(self.num_envs, dtype=bool)
        return {"state": self._states.copy(), "_state": every, "force": self._forces.copy(), "_force": every.copy()}
