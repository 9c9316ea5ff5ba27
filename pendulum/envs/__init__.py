"""Gymnasium environments of the cart-pole: swing-up and balance, one copy or N at once (the ``[gym]`` extra).

Importing this subpackage registers, with ``gymnasium.register``:

- ``pendulum/CartPoleSwingUp-v0``: start hanging (theta near pi), swing up and balance;
- ``pendulum/CartPoleBalance-v0``: start near upright, balance;

each with ``max_episode_steps=1000`` (20 s at 50 Hz), the single-copy entry point
:class:`CartPole` and the vector entry point :class:`CartPoleVector`.  Importing
:mod:`pendulum` does not import Gymnasium; importing ``pendulum.envs`` without it
raises ImportError with the command that installs it.

- :class:`CartPole`: one cart-pole (continuous force ``u = u_max a``, ``a`` in [-1, 1],
  held over the control period; observation ``[x, sin(theta), cos(theta), xdot,
  thetadot]``; dm_control's smooth reward; the track's end terminates).
- :class:`CartPoleVector`: N copies on the compiled batch integrator, next-step autoreset.
- :func:`swingup_reward`, :func:`tolerance`: the reward and dm_control's tolerance it is made of.
- :func:`observe`, :func:`start_states`, :func:`action_space`, :func:`observation_space`:
  the observation, the random starts and the spaces.
- :class:`HeldForce`: the plant over one control period under a constant force (what a step integrates).
- The defaults :data:`DEFAULT_U_MAX`, :data:`DEFAULT_X_MAX`, :data:`DEFAULT_PERIOD`,
  :data:`MAX_EPISODE_STEPS`, the integration tolerances :data:`RTOL`, :data:`ATOL`, the
  tasks :data:`TASKS` and the registered :data:`ENV_IDS`.

Examples
--------
>>> import gymnasium
>>> import pendulum.envs
>>> env = gymnasium.make("pendulum/CartPoleSwingUp-v0", x_max=1.0)
>>> obs, info = env.reset(seed=42)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
>>> obs.shape, 0.0 <= reward <= 1.0
((5,), True)
"""

try:
    import gymnasium
except ImportError as error:  # the optional extra
    raise ImportError(
        'pendulum.envs needs Gymnasium, which is not installed: pip install "pendulum-swingup[gym]"'
    ) from error

from pendulum.envs._cartpole import CartPole, action_space, observation_space
from pendulum.envs._task import (
    ATOL,
    DEFAULT_PERIOD,
    DEFAULT_U_MAX,
    DEFAULT_X_MAX,
    HELD_FORCE,
    MAX_EPISODE_STEPS,
    RTOL,
    TASKS,
    HeldForce,
    observe,
    start_states,
    swingup_reward,
    tolerance,
)
from pendulum.envs._vector import CartPoleVector

__all__ = [
    "ATOL",
    "DEFAULT_PERIOD",
    "DEFAULT_U_MAX",
    "DEFAULT_X_MAX",
    "ENV_IDS",
    "HELD_FORCE",
    "MAX_EPISODE_STEPS",
    "RTOL",
    "TASKS",
    "CartPole",
    "CartPoleVector",
    "HeldForce",
    "action_space",
    "observation_space",
    "observe",
    "start_states",
    "swingup_reward",
    "tolerance",
]

#: The registered environment ids and their tasks.
ENV_IDS = {"pendulum/CartPoleSwingUp-v0": "swingup", "pendulum/CartPoleBalance-v0": "balance"}

for _id, _task in ENV_IDS.items():
    if _id not in gymnasium.registry:  # (a second registration would warn)
        gymnasium.register(
            id=_id,
            entry_point="pendulum.envs:CartPole",
            vector_entry_point="pendulum.envs:CartPoleVector",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"task": _task},
        )
del _id, _task
