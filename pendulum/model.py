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
    """The force of law (9) at a state (4,) or batch (B, 4); a scalar array or (B,)."""
    state = _state(state)
    return evaluate("u_unified", state, controller.vector())[0][..., 0]


def closed_loop(state, controller: Unified = Unified(), params: Params = Params()) -> np.ndarray:
    """State derivative of the plant under law (9), shape (4,) or (B, 4)."""
    state = _state(state)
    return evaluate("f_cl", state, controller.vector(), params.vector())[0]


def closed_loop_jacobian(state, controller: Unified = Unified(), params: Params = Params()) -> np.ndarray:
    """Jacobian d(f_cl)/d(state) at any state, shape (4, 4) or (B, 4, 4)."""
    state = _state(state)
    return evaluate("jac_f_cl", state, controller.vector(), params.vector())[0]


def energy(state, params: Params = Params()) -> np.ndarray:
    """Total energy ``T + m g l (cos(theta) - 1)`` in J, a scalar array or (B,).

    Zero with the pendulum upright and everything at rest; ``-2 m g l`` hanging.
    """
    state = _state(state)
    return evaluate("energy", state, params.vector())[0][..., 0]


def energy_rate(state, u, params: Params = Params()) -> np.ndarray:
    """dE/dt along the open-loop flow with force ``u`` (equals ``u xdot - beta xdot^2``), in W."""
    state = _state(state)
    return evaluate("energy_rate", state, _force(u, state), params.vector())[0][..., 0]
