"""Typed numpy wrappers around the generated plant and the composed closed loop.

Every function takes a state (4,) or a batch of states (B, 4), ordered
:data:`STATE_NAMES`, and returns numpy arrays with a leading batch axis when
the input had one.  ``params`` and ``controller`` are keyword-only and
type-checked: passing one for the other raises TypeError.
"""

from __future__ import annotations

import numpy as np

from pendulum._validate import vector_or_batch
from pendulum.errors import InputError
from pendulum.model._closed_loop import closed_loop_of
from pendulum.model._controllers import Controller, Unified, check_controller
from pendulum.model._functions import STATE_NAMES, evaluate, evaluate_function
from pendulum.model._params import Params, check_params

__all__ = [
    "OPEN_LOOP_EQUILIBRIA",
    "STATE_NAMES",
    "closed_loop",
    "closed_loop_jacobian",
    "control_force",
    "dynamics",
    "energy",
    "energy_rate",
    "open_loop_linearization",
]

#: The open-loop equilibria at rest with u = 0 whose linearisation derive/ emits.
OPEN_LOOP_EQUILIBRIA = ("up", "down")


def _state(state) -> np.ndarray:
    return vector_or_batch("state", state, len(STATE_NAMES))


def _force(u, state: np.ndarray) -> np.ndarray:
    u = np.asarray(u, dtype=float)
    if not np.all(np.isfinite(u)):
        raise InputError("u contains NaN or infinite values")
    if state.ndim == 1:
        if u.size != 1:
            raise InputError(f"u must be a scalar for a single state, got shape {u.shape}")
        return u.reshape(1)
    if u.ndim == 0:
        return u.reshape(1)
    if u.shape != (state.shape[0],):
        raise InputError(f"u must be a scalar or have shape ({state.shape[0]},), got {u.shape}")
    return u[:, None]


def dynamics(state, u, *, params: Params = Params()) -> np.ndarray:
    """Open-loop state derivative, eq. (4) for general J and beta.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    u : float or array_like, shape (B,)
        Force on the cart, N.
    params : Params
        The plant.

    Returns
    -------
    numpy.ndarray, shape (4,) or (B, 4)
        ``[xdot, thetadot, xddot, thetaddot]``.

    Raises
    ------
    TypeError
        If ``params`` is not a Params.
    ValueError
        For badly shaped or non-finite states or forces.

    Examples
    --------
    >>> dynamics([0.0, 0.0, 0.0, 0.0], 0.0)
    array([0., 0., 0., 0.])

    Another plant's parameters give that plant's dynamics:

    >>> import pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> dynamics(furuta.equilibria["down"], 0.01, params=furuta.Params())[:2].tolist()
    [0.0, 0.0]
    """
    if not isinstance(params, Params) and getattr(type(params), "plant", None) is not None:
        from pendulum.model._plants import plant_dynamics  # (it imports this module's package)

        return plant_dynamics(state, u, params=params)
    params = check_params(params)
    state = _state(state)
    return evaluate("f", state, _force(u, state), params.vector())[0]


def control_force(state, *, params: Params = Params(), controller: Controller = Unified()) -> np.ndarray:
    """The force of a controller's law on the cart.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    params : Params
        The plant (laws may depend on it; law (9) does not).
    controller : Controller
        The law and its gains (default: the paper's law (9)).

    Returns
    -------
    numpy.ndarray, shape () or (B,)
        For law (9), ``u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot``, in N.

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.

    Examples
    --------
    >>> round(float(control_force([0.01, 3.141592653589793, 0.0, 0.0])), 9)  # the start of case 1: k1 x, sin(pi) ~ 0
    0.02
    """
    params, controller = check_params(params), check_controller(controller)
    state = _state(state)
    return evaluate_function(controller.law(), state, controller.vector(), params.vector())[0][..., 0]


def closed_loop(state, *, params: Params = Params(), controller: Controller = Unified()) -> np.ndarray:
    """State derivative of the plant under a controller, ``f(x, u(x))``.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    params : Params
        The plant.
    controller : Controller
        The law and its gains (default: the paper's law (9)).

    Returns
    -------
    numpy.ndarray, shape (4,) or (B, 4)
        ``[xdot, thetadot, xddot, thetaddot]``.

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.

    Examples
    --------
    >>> closed_loop([0.0, 0.0, 0.0, 0.0]).tolist()  # upright at rest is an equilibrium, eq. (10)
    [0.0, 0.0, 0.0, 0.0]
    """
    params, controller = check_params(params), check_controller(controller)
    state = _state(state)
    return evaluate_function(closed_loop_of(controller).rhs, state, controller.vector(), params.vector())[0]


def closed_loop_jacobian(state, *, params: Params = Params(), controller: Controller = Unified()) -> np.ndarray:
    """Jacobian of :func:`closed_loop` with respect to the state, at any state (algorithmic differentiation).

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        Where to linearise, ``[x, theta, xdot, thetadot]``.
    params : Params
        The plant.
    controller : Controller
        The law and its gains.

    Returns
    -------
    numpy.ndarray, shape (4, 4) or (B, 4, 4)
        ``A[i, j] = d(state_dot[i]) / d(state[j])``.

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.

    Examples
    --------
    >>> A = closed_loop_jacobian([0.0, 0.0, 0.0, 0.0], params=Params(beta=0.0))
    >>> round(float(A[2, 1]), 6)  # eq. (11): (4 k2 - 3 m g) / (4 M + m)
    106.114
    """
    params, controller = check_params(params), check_controller(controller)
    state = _state(state)
    return evaluate_function(closed_loop_of(controller).jacobian, state, controller.vector(), params.vector())[0]


def energy(state, *, params: Params = Params()) -> np.ndarray:
    """Total energy ``T + m g l (cos(theta) - 1)``.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    params : Params
        The plant.

    Returns
    -------
    numpy.ndarray, shape () or (B,)
        In J: zero upright at rest, ``-2 m g l`` hanging at rest.

    Raises
    ------
    TypeError
        If ``params`` is not a Params.

    Examples
    --------
    >>> round(float(energy([0.0, 3.141592653589793, 0.0, 0.0])), 6)  # -2 m g l
    -5.886
    """
    params = check_params(params)
    state = _state(state)
    return evaluate("energy", state, params.vector())[0][..., 0]


def energy_rate(state, u, *, params: Params = Params()) -> np.ndarray:
    """Rate of change of :func:`energy` along the open-loop flow with force ``u``.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    u : float or array_like, shape (B,)
        Force on the cart, N.
    params : Params
        The plant.

    Returns
    -------
    numpy.ndarray, shape () or (B,)
        dE/dt in W; derive/ proves it equals ``u xdot - beta xdot^2``.

    Raises
    ------
    TypeError
        If ``params`` is not a Params.

    Examples
    --------
    >>> float(energy_rate([0.0, 1.0, 2.0, 0.5], 3.0, params=Params(beta=0.5)))  # 3*2 - 0.5*2**2
    4.0
    """
    params = check_params(params)
    state = _state(state)
    return evaluate("energy_rate", state, _force(u, state), params.vector())[0][..., 0]


def open_loop_linearization(equilibrium: str = "up", *, params: Params = Params()) -> tuple[np.ndarray, np.ndarray]:
    """The open-loop linearisation ``A = df/dstate``, ``B = df/du`` at rest, u = 0 (eq. (4)).

    Parameters
    ----------
    equilibrium : {"up", "down"}
        Upright (theta = 0) or hanging (theta = pi), any cart position.
    params : Params
        The plant.

    Returns
    -------
    A : numpy.ndarray, shape (4, 4)
    B : numpy.ndarray, shape (4, 1)
        One column per input (the force), as ``control.lqr`` and ``control.ss`` take it.

    Raises
    ------
    TypeError
        If ``params`` is not a Params.
    ValueError
        For another equilibrium name.

    Examples
    --------
    >>> A, B = open_loop_linearization("up", params=Params(beta=0.0))
    >>> round(float(A[3, 1]), 4), round(float(B[2, 0]), 4)  # 3 g (M + m) / (l (4 M + m)), 4 / (4 M + m)
    (39.24, 0.8)
    """
    params = check_params(params)
    if equilibrium not in OPEN_LOOP_EQUILIBRIA:
        raise InputError(f"equilibrium must be one of {', '.join(OPEN_LOOP_EQUILIBRIA)}, got {equilibrium!r}")
    (A,) = evaluate(f"A_open_{equilibrium}", params.vector())
    (B,) = evaluate(f"B_open_{equilibrium}", params.vector())
    return A, np.reshape(B, (-1, 1))
