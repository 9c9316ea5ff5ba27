"""Typed numpy wrappers around the generated model Functions.

Every function takes a state (4,) or a batch of states (B, 4), ordered
:data:`STATE_NAMES`, and returns numpy arrays with a leading batch axis when
the input had one.
"""

from __future__ import annotations

import numpy as np

from pendulum._validate import vector_or_batch
from pendulum.controller import Unified
from pendulum.functions import evaluate
from pendulum.params import Params

__all__ = [
    "STATE_NAMES",
    "closed_loop",
    "closed_loop_jacobian",
    "control_force",
    "dynamics",
    "energy",
    "energy_rate",
]

#: State order used everywhere: cart position (m), angle from upright (rad),
#: cart velocity (m/s), angular velocity (rad/s).
STATE_NAMES = ("x", "theta", "xdot", "thetadot")


def _state(state) -> np.ndarray:
    return vector_or_batch("state", state, 4)


def _force(u, state: np.ndarray) -> np.ndarray:
    u = np.asarray(u, dtype=float)
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or infinite values")
    if state.ndim == 1:
        if u.size != 1:
            raise ValueError(f"u must be a scalar for a single state, got shape {u.shape}")
        return u.reshape(1)
    if u.ndim == 0:
        return u.reshape(1)
    if u.shape != (state.shape[0],):
        raise ValueError(f"u must be a scalar or have shape ({state.shape[0]},), got {u.shape}")
    return u[:, None]


def dynamics(state, u, params: Params = Params()) -> np.ndarray:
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

    Examples
    --------
    >>> dynamics([0.0, 0.0, 0.0, 0.0], 0.0)
    array([0., 0., 0., 0.])
    """
    state = _state(state)
    return evaluate("f", state, _force(u, state), params.vector())[0]


def control_force(state, controller: Unified = Unified()) -> np.ndarray:
    """The force of law (9) on the cart.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    controller : Unified
        The gains and the position command.

    Returns
    -------
    numpy.ndarray, shape () or (B,)
        ``u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot``, in N.

    Examples
    --------
    >>> round(float(control_force([0.01, 3.141592653589793, 0.0, 0.0])), 9)  # the start of case 1: k1 x, sin(pi) ~ 0
    0.02
    """
    state = _state(state)
    return evaluate("u_unified", state, controller.vector())[0][..., 0]


def closed_loop(state, controller: Unified = Unified(), params: Params = Params()) -> np.ndarray:
    """State derivative of the plant under law (9).

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        ``[x, theta, xdot, thetadot]``.
    controller : Unified
        The gains and the position command.
    params : Params
        The plant.

    Returns
    -------
    numpy.ndarray, shape (4,) or (B, 4)
        ``[xdot, thetadot, xddot, thetaddot]``.

    Examples
    --------
    >>> closed_loop([0.0, 0.0, 0.0, 0.0]).tolist()  # upright at rest is an equilibrium, eq. (10)
    [0.0, 0.0, 0.0, 0.0]
    """
    state = _state(state)
    return evaluate("f_cl", state, controller.vector(), params.vector())[0]


def closed_loop_jacobian(state, controller: Unified = Unified(), params: Params = Params()) -> np.ndarray:
    """Jacobian of :func:`closed_loop` with respect to the state, at any state.

    Parameters
    ----------
    state : array_like, shape (4,) or (B, 4)
        Where to linearise, ``[x, theta, xdot, thetadot]``.
    controller : Unified
        The gains and the position command.
    params : Params
        The plant.

    Returns
    -------
    numpy.ndarray, shape (4, 4) or (B, 4, 4)
        ``A[i, j] = d(state_dot[i]) / d(state[j])``.

    Examples
    --------
    >>> A = closed_loop_jacobian([0.0, 0.0, 0.0, 0.0], params=Params(beta=0.0))
    >>> round(float(A[2, 1]), 6)  # eq. (11): (4 k2 - 3 m g) / (4 M + m)
    106.114
    """
    state = _state(state)
    return evaluate("jac_f_cl", state, controller.vector(), params.vector())[0]


def energy(state, params: Params = Params()) -> np.ndarray:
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

    Examples
    --------
    >>> round(float(energy([0.0, 3.141592653589793, 0.0, 0.0])), 6)  # -2 m g l
    -5.886
    """
    state = _state(state)
    return evaluate("energy", state, params.vector())[0][..., 0]


def energy_rate(state, u, params: Params = Params()) -> np.ndarray:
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

    Examples
    --------
    >>> float(energy_rate([0.0, 1.0, 2.0, 0.5], 3.0, Params(beta=0.5)))  # 3*2 - 0.5*2**2
    4.0
    """
    state = _state(state)
    return evaluate("energy_rate", state, _force(u, state), params.vector())[0][..., 0]
