"""LQR for any plant at any of its equilibria: ``control.lqr`` on the plant's open-loop linearisation."""

from __future__ import annotations

import control
import numpy as np

from pendulum.model._plants import plant_of
from pendulum.model._weights import input_weight, state_weight

__all__ = ["LQR"]


class LQR:
    """The linear-quadratic regulator of a plant at an equilibrium: ``u = -K (state - equilibrium state)``.

    ``K`` and ``P`` are ``control.lqr``'s for the open-loop linearisation ``(A, B)`` of the plant at the
    equilibrium (u = 0), with the weights ``Q`` (state) and ``R`` (input).

    Parameters
    ----------
    params : Params
        The plant's parameters (any plant's: ``pendulum.plant(name).Params()``; they say which plant).
    Q : array_like, shape (n, n) or (n,), optional
        State weight, symmetric positive semidefinite; a vector is its diagonal (default: the identity).
    R : float or array_like, shape (1, 1), optional
        Input weight, positive (default 1); the forms ``control.lqr`` takes.
    equilibrium : str
        A name of the plant's equilibria (default ``"up"``).

    Attributes
    ----------
    plant : Plant
    K : numpy.ndarray, shape (1, n)
    P : numpy.ndarray, shape (n, n)
        The solution of the Riccati equation.
    closed_loop_eigenvalues : numpy.ndarray, shape (n,)
        Of ``A - B K``.

    Raises
    ------
    InputError
        For weights of the wrong shape, a Q that is not symmetric positive semidefinite, R not positive, or an
        unknown equilibrium; TypeError for params that are no plant's.

    Examples
    --------
    Balancing the double pendulum on a cart upright:

    >>> import pendulum
    >>> double = pendulum.plant("double_cartpole")
    >>> lqr = pendulum.LQR(params=double.Params(), Q=[1, 10, 10, 1, 1, 1], R=0.1)
    >>> lqr.K.shape, bool(lqr.closed_loop_eigenvalues.real.max() < 0)
    ((1, 6), True)
    >>> abs(lqr.force(double.equilibria["up"]))
    0.0
    """

    def __init__(self, *, params, Q=None, R=None, equilibrium: str = "up") -> None:
        self.plant = plant_of(params)
        self.params, self.equilibrium = params, equilibrium
        n = self.plant.n_states
        self.Q = np.eye(n) if Q is None else state_weight(Q, self.plant.state_names, diagonal=True)
        self.R = 1.0 if R is None else input_weight(R, owner="LQR", what="input", meaning="the weight on the input")
        A, B = self.plant.linearize(equilibrium, params)
        K, P, eigenvalues = control.lqr(A, B, self.Q, self.R)
        self.A, self.B = A, B
        self.K, self.P = np.asarray(K, dtype=float), np.asarray(P, dtype=float)
        self.closed_loop_eigenvalues = np.asarray(eigenvalues)
        self.state = self.plant.equilibrium(equilibrium)

    def force(self, state) -> float:
        """``-K (state - equilibrium state)``, the input at ``state``."""
        state = self.plant.check_state(state)
        return float(-(self.K @ (state - self.state))[0])

    def __repr__(self) -> str:
        return f"LQR(plant={self.plant.name!r}, equilibrium={self.equilibrium!r}, K={np.round(self.K, 4).tolist()})"
