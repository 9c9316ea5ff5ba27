"""What the cart-pole tasks share: the held force, one integration over a control period, the reward, the starts.

The plant is the derived one (eqs. (1)-(2), ``generated/``): a step holds the
force ``u = u_max a`` constant over the control period (zero-order hold) and
integrates the open-loop plant with it in compiled C, DOP853 of
:func:`pendulum.simulation.integrate_adaptive`, the held force being the one
gain of a :class:`pendulum.CasadiController` whose law returns it.  The
single and the vector environment step through the same :class:`HeldForce`,
so N single steps and one vector step of N copies are the same computation.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum.errors import InputError, SimulationError
from pendulum.model import PARAM_NAMES, STATE_NAMES, CasadiController, Params, check_params, closed_loop_of
from pendulum.simulation import CompilerError, find_compiler, integrate_adaptive

__all__ = [
    "ATOL",
    "DEFAULT_PERIOD",
    "DEFAULT_U_MAX",
    "DEFAULT_X_MAX",
    "HELD_FORCE",
    "MAX_EPISODE_STEPS",
    "RTOL",
    "TASKS",
    "HeldForce",
    "observe",
    "start_states",
    "swingup_reward",
    "tolerance",
]

#: Default force limit, N: the action ``a`` in [-1, 1] is the force ``u = u_max a`` (a lab rig's motor).
DEFAULT_U_MAX = 20.0
#: Default half-length of the track, m (Gymnasium's ``CartPole-v1`` threshold).  Lab rigs have +-0.4 to +-1 m;
#: pass ``x_max=``.  Measured: :class:`pendulum.EnergyLQR` at 20 N swings the paper's plant up within |x| <= 1.25 m.
DEFAULT_X_MAX = 2.4
#: Default control period, s (50 Hz): the force is held constant over it (zero-order hold).
DEFAULT_PERIOD = 0.02
#: Steps of an episode before it is truncated (1000 steps of 0.02 s = 20 s, the paper's horizon).
MAX_EPISODE_STEPS = 1000
#: Tolerances of the DOP853 integration of one control period.  Measured against SciPy's DOP853 at
#: rtol=1e-10, atol=1e-12: the next state agrees to ~1e-10 (tests/test_envs.py); a period takes 3 to 6 steps.
RTOL, ATOL = 1e-10, 1e-10
#: The tasks and their starts (see :func:`start_states`).
TASKS = ("swingup", "balance")

_NX = len(STATE_NAMES)


def _held_force() -> CasadiController:
    state, gains, params = ca.SX.sym("state", _NX), ca.SX.sym("gains", 1), ca.SX.sym("params", len(PARAM_NAMES))
    law = ca.Function("held_force", [state, gains, params], [gains[0]], ["state", "gains", "params"], ["u"])
    return CasadiController(law, [0.0], gain_names=("u",))


#: The zero-order hold as a controller: its law returns its one gain ``u``, the force held over the period, N.
HELD_FORCE = _held_force()


class HeldForce:
    """The plant over one control period under a constant force, for a batch of copies (compiled DOP853).

    Parameters
    ----------
    params : Params
        The plant (default: the paper's).
    period : float
        Control period, s (> 0).
    x_max : float
        Half-length of the track, m (> 0): a copy whose cart reaches ``|x| = x_max``
        within the period stops there (the event is located in the step, and the
        state returned is the one on the edge).
    threads : int
        Threads of a batch (the results do not depend on it).

    Raises
    ------
    TypeError
        If ``params`` is not a :class:`pendulum.Params`.
    ValueError
        If ``period`` or ``x_max`` is not a positive finite number.
    pendulum.simulation.CompilerError
        If no C compiler is found (the integration is compiled C).

    Examples
    --------
    >>> plant = HeldForce(period=0.02, x_max=2.4)
    >>> final, off_track = plant.step(np.array([[0.0, np.pi, 0.0, 0.0]]), np.array([10.0]))
    >>> round(float(final[0, 2]), 4), off_track.tolist()  # xdot after 20 ms at 10 N (1.25 kg effective, at rest)
    (0.1598, [False])
    """

    def __init__(self, *, params: Params = Params(), period: float, x_max: float, threads: int = 1) -> None:
        self.params = check_params(params)
        self.period = positive("HeldForce", "period", period, "s")
        self.x_max = positive("HeldForce", "x_max", x_max, "m")
        compiler = find_compiler()
        if compiler is None:
            raise CompilerError(
                "pendulum.envs integrates the plant in compiled C and found no C compiler (gcc or cc) on PATH; "
                "install one (apt-get install gcc)"
            )
        self._compiler, self._threads = compiler, int(threads)
        self._loop = closed_loop_of(HELD_FORCE)
        self._plant = self.params.vector()
        self._t_out = np.array([self.period])

    def step(self, states: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integrate each copy over one period from its state under its constant force.

        Parameters
        ----------
        states : numpy.ndarray, shape (B, 4)
            States ``[x, theta, xdot, thetadot]`` at the start of the period, on the track.
        forces : numpy.ndarray, shape (B,)
            The force held over the period on each cart, N.

        Returns
        -------
        final : numpy.ndarray, shape (B, 4)
            The states at the end of the period, or on the track's edge (``|x| = x_max``) where the cart reached it.
        off_track : numpy.ndarray of bool, shape (B,)
            Where the cart reached the edge.

        Raises
        ------
        pendulum.SimulationError
            If an integration fails (a non-finite state), naming the copy and its state.

        Examples
        --------
        >>> plant = HeldForce(period=0.2, x_max=0.1)
        >>> final, off_track = plant.step(np.zeros((2, 4)), np.array([20.0, -1.0]))
        >>> final[:, 0].round(3).tolist(), off_track.tolist()  # 20 N reaches the edge at 0.1 m, -1 N does not
        ([0.1, -0.017], [True, False])
        """
        runs = integrate_adaptive(
            self._loop, states, forces[:, None], self._plant, self._t_out, compiler=self._compiler,
            method="dop853", rtol=RTOL, atol=ATOL, x_max=self.x_max, threads=self._threads,
        )  # fmt: skip
        off_track = runs.status == "off-track"
        failed = ~(off_track | (runs.status == "ok"))
        if failed.any():
            i = int(np.argmax(failed))
            raise SimulationError(
                f"the integration of copy {i} over the control period failed ({runs.status[i]}) from the state "
                f"{states[i].tolist()} under {forces[i]:g} N; reset the environment",
                float(runs.t_reached[i]),
            )
        final = runs.final
        # On the edge to the rounding of the root: put it on the edge, so that the observation is in its space.
        final[off_track, 0] = np.copysign(self.x_max, final[off_track, 0])
        return final, off_track


def tolerance(x, *, margin: float, sigmoid: str = "gaussian", value_at_margin: float = 0.1):
    """1 at ``x = 0``, falling to ``value_at_margin`` at ``|x| = margin``: dm_control's ``rewards.tolerance``.

    The case of dm_control's function with ``bounds=(0, 0)`` (Tassa et al., *DeepMind Control
    Suite*, 2018, ``dm_control/utils/rewards.py``), which is all the swing-up reward uses:
    ``"gaussian"`` is ``exp(-(x s)^2 / 2)`` with ``s = sqrt(-2 ln(value_at_margin)) / margin``;
    ``"quadratic"`` is ``1 - (x s)^2`` with ``s = sqrt(1 - value_at_margin) / margin``, and 0
    where ``|x s| >= 1``.

    Parameters
    ----------
    x : float or array_like
        Distance from the target (here the target is 0).
    margin : float
        Distance at which the value is ``value_at_margin`` (> 0).
    sigmoid : {"gaussian", "quadratic"}
        Shape of the fall.
    value_at_margin : float
        Value at ``|x| = margin``: in (0, 1) for ``"gaussian"``, in [0, 1) for ``"quadratic"``.

    Returns
    -------
    numpy.ndarray
        Same shape as ``x``, in [0, 1].

    Raises
    ------
    ValueError
        For an unknown sigmoid, a margin that is not positive, or a value at the margin out of range.

    Examples
    --------
    >>> tolerance([0.0, 2.0], margin=2.0).round(12).tolist()
    [1.0, 0.1]
    >>> tolerance([0.5, 1.0], margin=1.0, sigmoid="quadratic", value_at_margin=0.0).tolist()
    [0.75, 0.0]
    """
    if not margin > 0:
        raise InputError(f"margin must be positive, got {margin!r}")
    d = np.asarray(x, dtype=float) / margin
    if sigmoid == "gaussian":
        if not 0 < value_at_margin < 1:
            raise InputError(f"value_at_margin must be in (0, 1) for the gaussian, got {value_at_margin!r}")
        return np.exp(-0.5 * (d * math.sqrt(-2.0 * math.log(value_at_margin))) ** 2)
    if sigmoid == "quadratic":
        if not 0 <= value_at_margin < 1:
            raise InputError(f"value_at_margin must be in [0, 1) for the quadratic, got {value_at_margin!r}")
        scaled = d * math.sqrt(1.0 - value_at_margin)
        return np.where(np.abs(scaled) < 1.0, 1.0 - scaled**2, 0.0)
    raise InputError(f"unknown sigmoid {sigmoid!r}; expected 'gaussian' or 'quadratic'")


def swingup_reward(states, actions):
    """dm_control's smooth cart-pole reward, in [0, 1]: upright, centred, small control, small angular velocity.

    The reward of dm_control's ``cartpole`` swing-up and balance tasks (Tassa et al., *DeepMind
    Control Suite*, 2018, ``dm_control/suite/cartpole.py``, ``_get_reward`` with
    ``sparse=False``), with the :func:`tolerance` above and this package's angle (theta = 0 upright)::

        upright        = (cos(theta) + 1) / 2
        centered       = (1 + tolerance(x, margin=2)) / 2
        small_control  = (4 + tolerance(a, margin=1, value_at_margin=0, sigmoid="quadratic")) / 5
        small_velocity = (1 + tolerance(thetadot, margin=5)) / 2
        reward         = upright * small_control * small_velocity * centered

    where ``a = u / u_max`` is the action.  It is evaluated at the state reached at the end of
    the control period, as dm_control does.  (dm_control averages ``upright`` over the poles; there
    is one.)

    Parameters
    ----------
    states : array_like, shape (..., 4)
        States ``[x, theta, xdot, thetadot]`` (m, rad, m/s, rad/s).
    actions : array_like, shape (...)
        Actions ``a = u / u_max`` in [-1, 1].

    Returns
    -------
    numpy.ndarray, shape (...)

    Examples
    --------
    >>> float(swingup_reward([0.0, 0.0, 0.0, 0.0], 0.0))  # upright, centred, at rest, no force
    1.0
    >>> round(float(swingup_reward([0.0, np.pi, 0.0, 0.0], 0.0)), 12)  # hanging
    0.0
    """
    states = np.asarray(states, dtype=float)
    upright = (np.cos(states[..., 1]) + 1.0) / 2.0
    centered = (1.0 + tolerance(states[..., 0], margin=2.0)) / 2.0
    small_control = (4.0 + tolerance(actions, margin=1.0, value_at_margin=0.0, sigmoid="quadratic")) / 5.0
    small_velocity = (1.0 + tolerance(states[..., 3], margin=5.0)) / 2.0
    return upright * small_control * small_velocity * centered


def observe(states: np.ndarray) -> np.ndarray:
    """The observations ``[x, sin(theta), cos(theta), xdot, thetadot]`` of states ``[x, theta, xdot, thetadot]``.

    Parameters
    ----------
    states : numpy.ndarray, shape (..., 4)
        States (m, rad, m/s, rad/s).

    Returns
    -------
    numpy.ndarray, shape (..., 5), float64
        A new array.

    Examples
    --------
    >>> observe(np.array([0.5, np.pi / 2, 1.0, 2.0])).round(12).tolist()
    [0.5, 1.0, 0.0, 1.0, 2.0]
    """
    theta = states[..., 1]
    return np.stack([states[..., 0], np.sin(theta), np.cos(theta), states[..., 2], states[..., 3]], axis=-1)


def start_states(task: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` random initial states of a task, as dm_control's cart-pole tasks draw them.

    ``"swingup"``: hanging, ``x = 0.01 N(0,1)``, ``theta = pi + 0.01 N(0,1)``;
    ``"balance"``: near upright, ``x ~ U(-0.1, 0.1)`` m, ``theta ~ U(-0.034, 0.034)`` rad;
    both with velocities ``0.01 N(0,1)`` (m/s, rad/s).

    Parameters
    ----------
    task : {"swingup", "balance"}
        The task.
    rng : numpy.random.Generator
        The environment's generator.
    n : int
        Number of states.

    Returns
    -------
    numpy.ndarray, shape (n, 4)

    Raises
    ------
    ValueError
        For an unknown task.

    Examples
    --------
    >>> states = start_states("swingup", np.random.default_rng(0), 3)
    >>> states.shape, bool(np.all(np.abs(states[:, 1] - np.pi) < 0.05))
    ((3, 4), True)
    """
    if task == "swingup":
        position = 0.01 * rng.standard_normal(n)
        angle = np.pi + 0.01 * rng.standard_normal(n)
    elif task == "balance":
        position = rng.uniform(-0.1, 0.1, n)
        angle = rng.uniform(-0.034, 0.034, n)
    else:
        raise InputError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    velocities = 0.01 * rng.standard_normal((n, 2))
    return np.column_stack([position, angle, velocities])


def given_states(value, n: int, x_max: float, owner: str) -> np.ndarray:
    """``options["state"]`` of a reset as (n, 4) finite states on the track (one row shared if 1-D), else ValueError."""
    shape = "(4,)" if n == 1 else f"(4,) or ({n}, 4)"
    states = finite_array(f'{owner}.reset: options["state"]', value, f"of shape {shape}")
    if states.shape == (_NX,):
        states = np.broadcast_to(states, (n, _NX))
    if states.shape != (n, _NX):
        raise InputError(
            f'{owner}.reset: options["state"] must have shape {shape} ordered [{", ".join(STATE_NAMES)}], '
            f"got {states.shape}"
        )
    if np.any(np.abs(states[:, 0]) > x_max):
        raise InputError(f'{owner}.reset: options["state"] puts a cart off the track |x| <= x_max = {x_max:g} m')
    return np.array(states, dtype=float)


def positive(owner: str, name: str, value: object, unit: str) -> float:
    """``value`` as a positive finite float, else ValueError naming ``owner.name`` and its unit."""
    number = real_number(owner, name, value)
    if not number > 0:
        raise InputError(f"{owner}.{name} must be positive ({unit}), got {value!r}")
    return number


def check_task(task: str) -> str:
    """``task`` if it is one of :data:`TASKS`, else ValueError naming them."""
    if task not in TASKS:
        raise InputError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    return task


def forces_of(actions, n: int, u_max: float, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """The actions as (n,) numbers clipped to [-1, 1], and the forces ``u_max a``, N; ValueError if not finite."""
    values = np.asarray(actions, dtype=float)
    if values.size != n:
        raise InputError(
            f"{owner}.step: expected {n} action{'s' if n > 1 else ''} in [-1, 1], got shape {values.shape}"
        )
    values = values.reshape(n)
    if not np.isfinite(values).all():
        raise InputError(f"{owner}.step: the action must be finite, got {values.tolist()[:4]}")
    values = np.clip(values, -1.0, 1.0)
    return values, u_max * values
