"""Time-varying LQR along an optimal manoeuvre: :class:`TrajectoryLQR`, a sampled controller.

Along an :class:`~pendulum.optimal.OptimalTrajectory` the plant is linearised, ``A(t) = df/dstate`` and
``B(t) = df/du`` on the nominal, and the Riccati differential equation

    -dP/dt = A' P + P A - P B R^-1 B' P + Q,    P(t_final) = Qf,

is integrated backwards from the end of the manoeuvre.  The feedback ``u = u_nom(t) - K(t) (state - x_nom(t))``
with ``K = R^-1 B' P`` tracks the manoeuvre; at and after ``t_final`` an LQR at the upright (the "catch")
balances.  ``Qf`` defaults to the catch's own Riccati solution, so that the cost-to-go is continuous at the
hand-over.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum._weights import input_weight, state_weight
from pendulum.errors import InputError, InputTypeError
from pendulum.model import LQR, Plant
from pendulum.optimal._swing_up import OptimalTrajectory

__all__ = ["TrajectoryLQR"]

#: Grid points per interval of the trajectory, where the nominal state and P are stored.  Between them
#: both are cubic Hermite interpolants with their exact derivatives (f, and the Riccati right-hand side),
#: an O(h^4) error: with 16 points on the ~18 ms intervals of a 60-interval swing-up (h ~ 1.1 ms) the
#: interpolated nominal is within 1e-8 of an independent integration (tests/test_trajectory_lqr.py).
POINTS_PER_INTERVAL = 16

#: CVODES' tolerances for the nominal and the Riccati equation.
RTOL = 1e-10
ATOL = 1e-10


class TrajectoryLQR:
    """Time-varying LQR that tracks an optimal manoeuvre, then an LQR that balances: a sampled controller.

    The nominal is the plant's exact response to the trajectory's piecewise-constant input: each interval
    is integrated by CVODES from its transcribed start state (as :meth:`OptimalTrajectory.verify` does), so
    the nominal jumps at the interval ends by the transcription's own error (``verify()``'s
    ``max_state_deviation``).  On that nominal ``A(t)`` and ``B(t)`` are CasADi's Jacobians of the plant's
    dynamics, and the Riccati differential equation is integrated backwards from ``P(t_final) = Qf`` by
    CVODES, interval by interval (the state backwards with it, over one short interval at a time).  The
    nominal and ``P`` are stored on :data:`POINTS_PER_INTERVAL` points of each interval and interpolated
    between them by cubic Hermite polynomials with their exact derivatives.

    At a sample time ``t < t_final`` the input is ``u_nom(t) - K(t) (state - x_nom(t))``, ``K = R^-1 B(t)' P(t)``,
    with the error in every pendulum angle wrapped into (-pi, pi] (a turn more is the same configuration);
    at and after ``t_final`` it is the catch's ``catch.force(state)``, the angles wrapped about the upright.
    Run it with :func:`pendulum.simulate` and a ``sample_time`` (a zero-order hold, as on a lab rig).

    Parameters
    ----------
    trajectory : OptimalTrajectory
        The manoeuvre to track (:func:`pendulum.optimal.swing_up`).
    Q : array_like, shape (n, n) or (n,), optional
        State weight, symmetric positive semidefinite; a vector is its diagonal (default: the identity).
    R : float or array_like, shape (1, 1), optional
        Input weight, positive (default 1).
    Qf : array_like, shape (n, n) or (n,), optional
        The cost-to-go at ``t_final``, symmetric positive semidefinite (default: ``catch.P``).
    catch : LQR, optional
        The regulator after ``t_final`` (default: ``pendulum.LQR(params=trajectory.params, Q=Q, R=R)`` at the
        plant's upright, its ``x_ref`` the target's track coordinate).

    Attributes
    ----------
    name : str
        ``"trajectory_lqr"``.
    x_ref : float
        The target's track coordinate (0 for the default target): what a run's status measures against.
    plant : Plant
    trajectory : OptimalTrajectory
    catch : LQR
    Q : numpy.ndarray, shape (n, n)
    R : float
    Qf : numpy.ndarray, shape (n, n)
    t_final : float
    grid : numpy.ndarray, shape (N * POINTS_PER_INTERVAL + 1,)
        The times where the nominal and P are stored.

    Raises
    ------
    InputTypeError
        If ``trajectory`` is not an OptimalTrajectory or ``catch`` not an LQR of the trajectory's plant.
    InputError
        For ``Q``, ``R`` or ``Qf`` of the wrong shape or sign, or a target that is not the upright at rest
        without a ``catch`` for it.

    Examples
    --------
    >>> import numpy as np
    >>> import pendulum
    >>> from pendulum.optimal import TrajectoryLQR, swing_up
    >>> best = swing_up(u_max=20.0, x_max=0.5, intervals=60)
    >>> tracker = TrajectoryLQR(best)
    >>> tracker.gain(0.3).shape, bool(np.allclose(tracker.nominal(0.0)[0], [0, np.pi, 0, 0]))
    ((1, 4), True)
    >>> run = pendulum.simulate([0, np.pi, 0, 0], best.t_final + 4, controller=tracker, sample_time=0.005,
    ...                         u_max=20.0, x_max=0.5)
    >>> run.status
    'converged'
    """

    name = "trajectory_lqr"

    def __init__(self, trajectory: OptimalTrajectory, *, Q=None, R=None, Qf=None, catch: LQR | None = None) -> None:
        if not isinstance(trajectory, OptimalTrajectory):
            raise InputTypeError(
                f"trajectory must be a pendulum.optimal.OptimalTrajectory (from swing_up), "
                f"got {type(trajectory).__name__}"
            )
        owner: Plant = trajectory.plant
        n = owner.n_states
        self.plant, self.trajectory = owner, trajectory
        self.Q = np.eye(n) if Q is None else state_weight(Q, owner.state_names, diagonal=True)
        self.R = 1.0 if R is None else input_weight(R, owner="TrajectoryLQR", what="input", meaning="the weight")
        roles = owner.roles
        target = np.asarray(trajectory.states[-1], dtype=float)
        self.x_ref = float(target[roles.track])
        if catch is None:
            _check_upright(owner, target)
            catch = LQR(params=trajectory.params, Q=self.Q, R=self.R, equilibrium=owner.upright, x_ref=self.x_ref)
        elif not isinstance(catch, LQR):
            raise InputTypeError(f"catch must be a pendulum.LQR, got {type(catch).__name__}")
        elif catch.plant is not owner:
            raise InputTypeError(
                f"catch is an LQR of the {catch.plant.name!r} plant; the trajectory is the {owner.name!r} plant's"
            )
        self.catch = catch
        self.Qf = np.asarray(catch.P, dtype=float) if Qf is None else _terminal_weight(Qf, owner.state_names)
        self.t_final = trajectory.t_final
        self._angles = np.array(roles.angles, dtype=int)
        self._upright = np.array(roles.upright, dtype=float)
        self._params = trajectory.params.vector()
        self._build()

    # -- construction ---------------------------------------------------------------------------------------

    def _build(self) -> None:
        """The nominal (forwards) and P (backwards), interval by interval, on the grid."""
        traj, n, m = self.trajectory, self.plant.n_states, POINTS_PER_INTERVAL
        forward, backward, rhs = _integrators(self.plant)
        weights = np.concatenate([self.Q.ravel(), [self.R]])
        N = traj.inputs.size
        times = np.asarray(traj.times, dtype=float)
        s = np.linspace(0.0, 1.0, m + 1)
        self.grid = np.concatenate([times[k] + (times[k + 1] - times[k]) * s[:-1] for k in range(N)] + [times[-1:]])
        X = np.empty((N, m + 1, n))  # the nominal on each interval's m + 1 points (its ends included)
        P = np.empty((N, m + 1, n, n))
        for k in range(N):
            h = float(times[k + 1] - times[k])
            p = np.concatenate([[traj.inputs[k]], self._params, [h]])
            X[k, 0] = traj.states[k]
            X[k, 1:] = np.asarray(forward(x0=traj.states[k], p=p)["xf"]).T
        end = self.Qf
        for k in reversed(range(N)):
            h = float(times[k + 1] - times[k])
            p = np.concatenate([[traj.inputs[k]], self._params, [h], weights])
            z0 = np.concatenate([X[k, -1], end.ravel(order="F")])
            path = np.asarray(backward(x0=z0, p=p)["xf"]).T  # at sigma = 1/m, ..., 1: t = t_{k+1} - h sigma
            P[k, -1] = end
            P[k, :-1] = path[::-1, n:].reshape(m, n, n, order="F")
            P[k] = 0.5 * (P[k] + np.swapaxes(P[k], 1, 2))  # symmetric to rounding
            end = P[k, 0]
        # derivatives at the points, for the Hermite interpolants
        U = np.repeat(traj.inputs[:, None], m + 1, axis=1).ravel()
        flat_x = X.reshape(-1, n)
        flat_p = P.reshape(-1, n, n)
        # each P is flattened column by column (CasADi's order): transpose each matrix, then flatten rows
        columns = np.swapaxes(flat_p, 1, 2).reshape(-1, n * n)
        out = rhs.map(flat_x.shape[0])(flat_x.T, U[None, :], self._params, weights, columns.T)
        self._X, self._P = X, P
        self._dX = np.asarray(out[0]).T.reshape(N, m + 1, n)
        self._dP = np.swapaxes(np.asarray(out[1]).T.reshape(N, m + 1, n, n), 2, 3)
        self._B = _input_jacobian(self.plant)

    # -- evaluation -----------------------------------------------------------------------------------------

    def _locate(self, t: float) -> tuple[int, int, float, float]:
        """The interval k, the grid cell j in it, the position theta in [0, 1] in the cell and its length."""
        times = self.trajectory.times
        # a sample time that is a node to rounding (k * sample_time) takes the next interval's input
        after = np.searchsorted(times, t + 1e-12 * max(1.0, self.t_final), side="right")
        k = int(np.clip(after - 1, 0, times.size - 2))
        h = (times[k + 1] - times[k]) / POINTS_PER_INTERVAL
        position = (t - times[k]) / h
        j = int(min(max(math.floor(position), 0), POINTS_PER_INTERVAL - 1))
        return k, j, position - j, h

    def nominal(self, t: float) -> tuple[np.ndarray, float]:
        """The nominal state and input at time ``t`` (at and after ``t_final``: the target, u = 0).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        x_nom : numpy.ndarray, shape (n,)
            The plant's response to the trajectory's input, from the transcribed state at the start of the
            interval ``t`` falls in.
        u_nom : float
            The trajectory's input there (:meth:`OptimalTrajectory.u`).

        Examples
        --------
        >>> from pendulum.optimal import TrajectoryLQR, swing_up
        >>> tracker = TrajectoryLQR(swing_up(u_max=20.0, x_max=0.5, intervals=60))
        >>> x_nom, u_nom = tracker.nominal(tracker.t_final)
        >>> float(abs(x_nom).max()) < 1e-9, u_nom
        (True, 0.0)
        """
        t = float(t)
        if t >= self.t_final:
            return np.array(self.trajectory.states[-1], dtype=float), 0.0
        k, j, theta, h = self._locate(t)
        x = _hermite(self._X[k, j], self._X[k, j + 1], self._dX[k, j], self._dX[k, j + 1], theta, h)
        return x, float(self.trajectory.inputs[k])

    def riccati(self, t: float) -> np.ndarray:
        """The solution ``P(t)`` of the Riccati differential equation (``Qf`` at and after ``t_final``).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray, shape (n, n)

        Examples
        --------
        >>> import numpy as np
        >>> from pendulum.optimal import TrajectoryLQR, swing_up
        >>> tracker = TrajectoryLQR(swing_up(u_max=20.0, x_max=0.5, intervals=60))
        >>> bool(np.allclose(tracker.riccati(tracker.t_final), tracker.catch.P))
        True
        """
        t = float(t)
        if t >= self.t_final:
            return self.Qf.copy()
        k, j, theta, h = self._locate(t)
        return _hermite(self._P[k, j], self._P[k, j + 1], self._dP[k, j], self._dP[k, j + 1], theta, h)

    def gain(self, t: float) -> np.ndarray:
        """The feedback gain ``K(t) = R^-1 B(t)' P(t)`` (the catch's ``K`` at and after ``t_final``).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray, shape (1, n)

        Examples
        --------
        >>> import numpy as np
        >>> from pendulum.optimal import TrajectoryLQR, swing_up
        >>> tracker = TrajectoryLQR(swing_up(u_max=20.0, x_max=0.5, intervals=60))
        >>> bool(np.allclose(tracker.gain(tracker.t_final), tracker.catch.K))
        True
        """
        t = float(t)
        if t >= self.t_final:
            return np.array(self.catch.K, dtype=float)
        x, u = self.nominal(t)
        B = np.asarray(self._B(x, u, self._params)).reshape(-1, 1)
        return (B.T @ self.riccati(t)) / self.R

    def sample(self, t: float, state) -> float:
        """The input at sample time ``t`` and ``state``: the tracking law before ``t_final``, the catch's after.

        Parameters
        ----------
        t : float
            Time, s (the manoeuvre starts at 0).
        state : array_like, shape (n,)

        Returns
        -------
        float
            Not clipped: the run clips it to its ``u_max``.

        Examples
        --------
        >>> from pendulum.optimal import TrajectoryLQR, swing_up
        >>> best = swing_up(u_max=20.0, x_max=0.5, intervals=60)
        >>> tracker = TrajectoryLQR(best)
        >>> tracker.sample(0.0, best.states[0]) == float(best.inputs[0])
        True
        """
        state = np.asarray(state, dtype=float)
        t = float(t)
        if t >= self.t_final:
            near = state.copy()
            near[self._angles] = self._upright + _wrap(state[self._angles] - self._upright)
            return float(self.catch.force(near))
        x, u = self.nominal(t)
        error = state - x
        error[self._angles] = _wrap(error[self._angles])
        return float(u - (self.gain(t) @ error)[0])

    def __repr__(self) -> str:
        return (
            f"TrajectoryLQR(plant={self.plant.name!r}, t_final={self.t_final:.4g}, "
            f"intervals={self.trajectory.inputs.size})"
        )


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    return angle - 2.0 * np.pi * np.ceil((angle - np.pi) / (2.0 * np.pi))


def _hermite(y0, y1, d0, d1, theta: float, h: float):
    """The cubic Hermite interpolant of values ``y0, y1`` and time derivatives ``d0, d1`` over a cell of length
    ``h``, at the fraction ``theta`` of it."""
    t2, t3 = theta * theta, theta * theta * theta
    return (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + theta) * h * d0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * h * d1


def _check_upright(owner: Plant, target: np.ndarray) -> None:
    """The default catch balances at the upright: a target elsewhere needs a catch of its own."""
    roles = owner.roles
    up = owner.equilibrium(owner.upright)
    rest = np.delete(target - up, [roles.track, *roles.angles])
    angles = _wrap(target[list(roles.angles)] - up[list(roles.angles)])
    if np.abs(rest).max(initial=0.0) > 1e-6 or np.abs(angles).max(initial=0.0) > 1e-6:
        raise InputError(
            f"trajectory ends at {np.round(target, 6).tolist()}, not the {owner.name!r} plant's upright at rest: "
            f"give catch=, a pendulum.LQR that balances there"
        )


def _terminal_weight(Qf, names: tuple[str, ...]) -> np.ndarray:
    """``Qf`` checked as ``Q`` is, the messages naming ``Qf``."""
    try:
        return state_weight(Qf, names, diagonal=True)
    except InputError as error:
        message = str(error)
        raise InputError("Qf" + message[1:] if message.startswith("Q ") else message) from None


@lru_cache(maxsize=16)  # once per plant: every TrajectoryLQR of a plant shares its integrators
def _integrators(owner: Plant) -> tuple[ca.Function, ca.Function, ca.Function]:
    """CVODES forwards over one interval (the nominal), CVODES backwards over one (state and P), and the right-
    hand sides at points (for the interpolants); time scaled to [0, 1] by the interval's length h."""
    n, m = owner.n_states, POINTS_PER_INTERVAL
    f = owner.dynamics_function
    x, u = ca.SX.sym("x", n), ca.SX.sym("u")
    params = ca.SX.sym("params", len(owner.parameters))
    h = ca.SX.sym("h")
    Pv = ca.SX.sym("P", n * n)
    weights = ca.SX.sym("weights", n * n + 1)
    P = ca.reshape(Pv, n, n)
    Q, R = ca.reshape(weights[: n * n], n, n), weights[n * n]
    xdot = f(x, u, params)
    A, B = ca.jacobian(xdot, x), ca.jacobian(xdot, u)
    minus_pdot = A.T @ P + P @ A - (P @ B) @ (B.T @ P) / R + Q  # -dP/dt
    options = {"abstol": ATOL, "reltol": RTOL, "max_num_steps": 100000}
    grid = [j / m for j in range(1, m + 1)]
    forward = ca.integrator(
        f"nominal_{owner.name}", "cvodes", {"x": x, "p": ca.vertcat(u, params, h), "ode": h * xdot}, 0.0, grid, options
    )
    # sigma = (t_{k+1} - t) / h: the state runs backwards with P (one interval only, so the unstable modes
    # amplify nothing: over 18 ms at the cart-pole's ~7 /s, by 1.1)
    z = ca.vertcat(x, Pv)
    ode = ca.vertcat(-h * xdot, h * ca.reshape(minus_pdot, n * n, 1))
    backward = ca.integrator(
        f"riccati_{owner.name}", "cvodes", {"x": z, "p": ca.vertcat(u, params, h, weights), "ode": ode}, 0.0, grid,
        options,
    )  # fmt: skip
    rhs = ca.Function(
        f"riccati_rhs_{owner.name}", [x, u, params, weights, Pv], [xdot, -ca.reshape(minus_pdot, n * n, 1)]
    )
    return forward, backward, rhs


@lru_cache(maxsize=16)
def _input_jacobian(owner: Plant) -> ca.Function:
    """``B(state, u, params) = df/du``."""
    f = owner.dynamics_function
    x, u = ca.SX.sym("x", owner.n_states), ca.SX.sym("u")
    params = ca.SX.sym("params", len(owner.parameters))
    return ca.Function(f"B_{owner.name}", [x, u, params], [ca.jacobian(f(x, u, params), u)])
