"""Single runs of the closed loop: :func:`simulate` and the :class:`Trajectory` it returns.

The right-hand side is the generated ``f_cl`` (law (9) substituted into
eqs. (1)-(2)); nothing here re-derives the model.  The default integrator is
CVODES (BDF with Newton iterations and the exact Jacobian from CasADi's
algorithmic differentiation); ``method="rk4"`` is the fixed-step classical
Runge-Kutta scheme also used by :func:`pendulum.simulate_batch`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum.compiled import rk4_graph
from pendulum.controller import Unified
from pendulum.errors import SimulationError
from pendulum.functions import casadi_function, numpy_expressions
from pendulum.params import Params

if TYPE_CHECKING:
    from pendulum.metrics import Metrics

__all__ = ["METHODS", "Trajectory", "rk4_grid", "simulate", "wrap_angle"]

#: Integration methods accepted by :func:`simulate`.
METHODS = ("cvodes", "rk4")


def wrap_angle(theta):
    """The angle wrapped into [-pi, pi), so that 0 is upright whatever the number of turns.

    Parameters
    ----------
    theta : float or array_like
        Angle(s) from upright, rad.

    Returns
    -------
    numpy.ndarray
        Same shape, in [-pi, pi).

    Examples
    --------
    >>> import numpy as np
    >>> float(wrap_angle(2 * np.pi + 0.1).round(12))
    0.1
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    """
    return np.mod(np.asarray(theta, dtype=float) + np.pi, 2 * np.pi) - np.pi


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Trajectory:
    """One simulated run of the closed loop.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Output times, s, from 0 to ``t_final``.
    states : numpy.ndarray, shape (N, 4)
        Columns ``[x, theta, xdot, thetadot]`` in m, rad, m/s, rad/s.
        ``theta`` is continuous (not wrapped): a full turn adds 2 pi.
    u : numpy.ndarray, shape (N,)
        Control force of law (9) at each output time, N.
    params : Params
        The plant.
    controller : Unified
        The gains.
    method : str
        ``"cvodes"`` or ``"rk4"``.
    info : dict
        Solver statistics (CVODES: steps, RHS evaluations, error-test
        failures; RK4: the step used and the number of steps).

    Examples
    --------
    >>> import numpy as np
    >>> traj = simulate([0.01, np.pi, 0, 0], 5.0, n_points=501)
    >>> float(traj.t[-1]), traj.states.shape, traj.u.shape
    (5.0, (501, 4), (501,))
    """

    t: np.ndarray
    states: np.ndarray
    u: np.ndarray
    params: Params
    controller: Unified
    method: str
    info: dict = field(default_factory=dict, compare=False)

    @property
    def x(self) -> np.ndarray:
        """Cart position, m."""
        return self.states[:, 0]

    @property
    def theta(self) -> np.ndarray:
        """Pendulum angle from upright, rad, not wrapped."""
        return self.states[:, 1]

    @property
    def xdot(self) -> np.ndarray:
        """Cart velocity, m/s."""
        return self.states[:, 2]

    @property
    def thetadot(self) -> np.ndarray:
        """Angular velocity, rad/s."""
        return self.states[:, 3]

    @property
    def theta_wrapped(self) -> np.ndarray:
        """Angle wrapped into [-pi, pi) (0 is upright), rad."""
        return wrap_angle(self.states[:, 1])

    def metrics(self, **options) -> Metrics:
        """The metrics of this run; see :func:`pendulum.metrics.compute_metrics` for definitions and options.

        Examples
        --------
        >>> traj = simulate([0.01, 3.141592653589793, 0, 0], 20.0)
        >>> m = traj.metrics()
        >>> bool(m.swing_up_time < 2.0)
        True
        """
        from pendulum.metrics import compute_metrics

        return compute_metrics(self.t, self.states, self.u, x_ref=self.controller.x_ref, **options)


def _x0(x0) -> np.ndarray:
    array = finite_array("x0", x0, "of shape (4,)")
    if array.shape != (4,):
        raise ValueError(f"x0 must have shape (4,) ordered [x, theta, xdot, thetadot], got shape {array.shape}")
    return np.array(array, dtype=float, order="C")  # a contiguous copy, safe to hand to CasADi buffers


def _positive(name: str, value) -> float:
    value = real_number("simulate", name, value)
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return value


def _n_points(n_points) -> int:
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    return int(n_points)


def rk4_grid(t_final: float, n_points: int, dt: float) -> tuple[int, float]:
    """Steps per output interval and the step actually used by the RK4 paths.

    Each of the ``n_points - 1`` output intervals is cut into
    ``ceil(interval / dt)`` equal steps, so the step used is ``dt`` or
    slightly less, and every output time is hit exactly.

    Parameters
    ----------
    t_final : float
        End time, s.
    n_points : int
        Number of output times over [0, t_final].
    dt : float
        Largest step wanted, s.

    Returns
    -------
    tuple of (int, float)
        Steps per output interval, and the step.

    Examples
    --------
    >>> rk4_grid(10.0, 2, 1e-3)
    (10000, 0.001)
    >>> rk4_grid(1.0, 4, 0.1)[0]
    4
    """
    interval = t_final / (n_points - 1)
    steps = max(1, math.ceil(interval / dt * (1 - 1e-12)))
    return steps, interval / steps


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _cvodes(t_final: float, n_points: int, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES on the generated closed loop with the output grid baked in; one per configuration."""
    f_cl = casadi_function("f_cl")
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p", 12)  # p = [gains (6), params (6)]
    grid = np.linspace(0.0, t_final, n_points)[1:]
    options = {
        "reltol": rtol,
        "abstol": atol,
        "max_num_steps": max_steps,
        "disable_internal_warnings": True,
    }
    return ca.integrator("pendulum_cvodes", "cvodes", {"x": x, "p": p, "ode": f_cl(x, p[:6], p[6:])}, 0.0,
                         list(grid), options)


def _failure(message: str, t_reached: float, t_final: float, method: str) -> SimulationError:
    return SimulationError(
        f"{method} integration failed at t = {t_reached:.6g} s (of {t_final:g} s): {message}; "
        "try other gains or initial state, a shorter t_final, or looser tolerances",
        t_reached,
    )


def simulate(
    x0,
    t_final: float,
    *,
    params: Params = Params(),
    controller: Unified = Unified(),
    method: str = "cvodes",
    rtol: float = 1e-8,
    atol: float = 1e-8,
    n_points: int = 2001,
    dt: float = 1e-3,
    max_steps: int = 100_000,
) -> Trajectory:
    """Simulate the pendulum on a cart under the unified controller, law (9).

    Parameters
    ----------
    x0 : array_like, shape (4,)
        Initial state ``[x, theta, xdot, thetadot]`` (m, rad, m/s, rad/s);
        theta = 0 is upright, pi hanging down.
    t_final : float
        End time, s (> 0).
    params : Params
        The plant (default: the paper's).
    controller : Unified
        The gains (default: the paper's, with x_ref = 0).
    method : {"cvodes", "rk4"}
        ``"cvodes"``: variable-step BDF with error control ``rtol``/``atol``.
        ``"rk4"``: fixed-step classical Runge-Kutta with step ``dt`` (or
        slightly less, see :func:`rk4_grid`).
    rtol, atol : float
        CVODES relative and absolute tolerances (> 0).
    n_points : int
        Number of output times, evenly spaced over [0, t_final] (>= 2).
    dt : float
        RK4 step, s (> 0); ignored by CVODES.
    max_steps : int
        CVODES step limit between two output times.

    Returns
    -------
    Trajectory
        Times, states (theta not wrapped) and control force.

    Raises
    ------
    ValueError
        If ``x0`` is not 4 finite numbers, ``t_final``, ``dt``, ``rtol`` or
        ``atol`` is not positive, ``n_points < 2`` or the method is unknown.
    SimulationError
        If the integration fails or a state becomes non-finite; the message
        and ``error.t_reached`` give the last time reached.

    Examples
    --------
    Case 1 of the paper: from hanging down, swing up and balance at x = 0.

    >>> import numpy as np
    >>> traj = simulate([0.01, np.pi, 0, 0], 20.0, rtol=1e-10, atol=1e-10)
    >>> traj.states.shape
    (2001, 4)
    >>> bool(abs(traj.theta_wrapped[-1]) < 1e-2)
    True
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    state0 = _x0(x0)
    t_final = _positive("t_final", t_final)
    n_points = _n_points(n_points)
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pendulum.Params, got {type(params).__name__}")
    if not isinstance(controller, Unified):
        raise ValueError(f"controller must be a pendulum.Unified, got {type(controller).__name__}")
    gains, plant = controller.vector(), params.vector()
    t = np.linspace(0.0, t_final, n_points)
    states = np.empty((n_points, 4))
    states[0] = state0
    if method == "cvodes":
        rtol, atol = _positive("rtol", rtol), _positive("atol", atol)
        integrator = _cvodes(t_final, n_points, rtol, atol, int(max_steps))
        # Evaluate through a CasADi buffer: CVODES writes the (4, N-1) column-major output straight
        # into the rows 1.. of `states` (row-major (N-1, 4)), with no DM conversions (~0.4 ms saved).
        buffer, evaluate = integrator.buffer()
        p_vector = np.concatenate([gains, plant])
        buffer.set_arg(0, memoryview(state0))
        buffer.set_arg(2, memoryview(p_vector))
        buffer.set_res(0, memoryview(states[1:]))
        try:
            evaluate()
        except RuntimeError as error:
            found = re.search(r'returned "(\w+)"', str(error))
            reason = f"CVODES returned {found.group(1)}" if found else str(error).splitlines()[-1]
            t_reached = float(buffer.stats().get("tcur", 0.0))  # the last output time reached
            raise _failure(reason, t_reached, t_final, "CVODES") from None
        stats = buffer.stats()
        info = {key: stats[key] for key in ("nsteps", "nfevals", "netfails")}
    else:
        dt = _positive("dt", dt)
        steps, h = rk4_grid(t_final, n_points, dt)
        states[1:] = np.asarray(rk4_graph(steps, n_points - 1)(state0, gains, plant, h)).T
        info = {"h": h, "steps": steps * (n_points - 1)}
    finite = np.isfinite(states).all(axis=1)
    if not finite.all():
        first_bad = int(np.argmin(finite))
        raise _failure("the state became non-finite", float(t[first_bad - 1]), t_final, method.upper())
    (u,) = numpy_expressions("u_unified")(states.T, gains, np)
    u = np.broadcast_to(np.asarray(u[0], dtype=float), t.shape).copy()
    return Trajectory(t=t, states=states, u=u, params=params, controller=controller, method=method, info=info)
