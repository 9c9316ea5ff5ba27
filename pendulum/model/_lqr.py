"""LQR for any plant at any of its equilibria: ``control.lqr`` on the plant's open-loop linearisation."""

from __future__ import annotations

import copy
from functools import lru_cache

import casadi as ca
import control
import numpy as np

from pendulum._validate import finite_array
from pendulum._weights import input_weight, state_weight
from pendulum.errors import InputError
from pendulum.model._controllers import CasadiController
from pendulum.model._plant import Plant
from pendulum.model._plants import plant_of

__all__ = ["LQR"]


class LQR(CasadiController):
    """The linear-quadratic regulator of a plant at an equilibrium: ``u = -K (state - equilibrium state)``.

    ``K`` and ``P`` are ``control.lqr``'s for the open-loop linearisation ``(A, B)`` of the plant at the
    equilibrium (u = 0), with the weights ``Q`` (state) and ``R`` (input).  It is a controller
    (:class:`pendulum.CasadiController`) of that plant: :func:`pendulum.simulate` and
    :func:`pendulum.simulate_batch` run it with the plant's params.  Its gains are ``K`` on the state
    (``K_<name>``), then ``x_ref``, the commanded value of the track coordinate (the equilibrium shifted
    along it; default 0).  Angles are not wrapped: it balances near the equilibrium, as linear feedback does.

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
    x_ref : float
        The commanded value of the plant's track coordinate (default 0).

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

    def __init__(self, *, params, Q=None, R=None, equilibrium: str = "up", x_ref: float = 0.0) -> None:
        owner = plant_of(params)
        self.params, self.equilibrium = params, equilibrium
        self.plant = owner
        n = self.plant.n_states
        self.Q = np.eye(n) if Q is None else state_weight(Q, self.plant.state_names, diagonal=True)
        self.R = 1.0 if R is None else input_weight(R, owner="LQR", what="input", meaning="the weight on the input")
        A, B = self.plant.linearize(equilibrium, params)
        K, P, eigenvalues = control.lqr(A, B, self.Q, self.R)
        self.A, self.B = A, B
        self.K, self.P = np.asarray(K, dtype=float), np.asarray(P, dtype=float)
        self.closed_loop_eigenvalues = np.asarray(eigenvalues)
        self.state = self.plant.equilibrium(equilibrium)
        names = (*(f"K_{name}" for name in owner.state_names), "x_ref")
        super().__init__(
            _law(owner, equilibrium), [*self.K.ravel().tolist(), x_ref], gain_names=names, name="lqr", plant=owner
        )

    def force(self, state) -> float:
        """``-K (state - equilibrium state - x_ref e_track)``, the input at ``state``."""
        state = self.plant.check_state(state)
        target = self.state.copy()
        target[self.plant.roles.track] += self.x_ref
        return float(-(self.K @ (state - target))[0])

    def with_gains(self, gains) -> LQR:
        """The same regulator with the gain vector ``gains`` (``K`` then ``x_ref``): ``K`` no longer the
        Riccati solution if it differs."""
        values = finite_array("gains", gains, f"of shape ({len(self.gain_names)},)")
        if values.shape != (len(self.gain_names),):
            raise InputError(f"gains must be {len(self.gain_names)} numbers for lqr, got shape {values.shape}")
        other = copy.copy(self)
        other._gains = values
        other.K = values[:-1].reshape(1, -1).copy()
        return other

    def __repr__(self) -> str:
        return f"LQR(plant={self.plant.name!r}, equilibrium={self.equilibrium!r}, K={np.round(self.K, 4).tolist()})"


@lru_cache(maxsize=64)  # one law per plant and equilibrium, so that every LQR of a plant shares compiled code
def _law(owner: Plant, equilibrium: str) -> ca.Function:
    n = owner.n_states
    state, gains = ca.SX.sym("state", n), ca.SX.sym("gains", n + 1)
    params = ca.SX.sym("params", len(owner.parameters))
    target = ca.DM(owner.equilibrium(equilibrium))
    shift = ca.DM.zeros(n)
    shift[owner.roles.track] = 1.0
    error = state - target - gains[n] * shift
    return ca.Function(f"lqr_{owner.name}_{equilibrium}", [state, gains, params], [-ca.dot(gains[:n], error)])
