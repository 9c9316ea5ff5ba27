"""Single runs of any closed loop: :func:`simulate` and the :class:`Trajectory` it returns.

The right-hand side is the composed closed loop ``f(x, u(x))`` of the
controller (:func:`pendulum.model.closed_loop_of`); nothing here re-derives
the model.  The default integrator is ``"auto"`` where a C compiler is found
(DOP853, switching to SciPy's variable-order BDF where the run is stiff),
else CVODES (BDF with Newton iterations and the exact Jacobian from CasADi's
algorithmic differentiation); ``method="rk4"`` is the fixed-step classical
Runge-Kutta scheme also used by :func:`pendulum.simulate_batch`;
``method="dopri5"``, ``"dop853"`` and ``"auto"`` are the adaptive methods of
:mod:`pendulum.simulation._adaptive` in compiled C.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, limit, real_number
from pendulum.errors import SimulationError
from pendulum.model import (
    STATE_NAMES,
    ClosedLoop,
    Controller,
    Params,
    Unified,
    check_controller,
    check_params,
    closed_loop_of,
    evaluate_function,
)
from pendulum.simulation import _adaptive
from pendulum.simulation._adaptive import (
    ADAPTIVE_METHODS,
    _available_compiler,
    _compiler_for,
    _force,
    _run_one,
)
from pendulum.simulation._cache import CompilerError
from pendulum.simulation._compiled import rk4_graph, track_events
from pendulum.simulation._limits import (
    AccuracyWarning,
    check_max_steps,
    check_output_size,
    check_steps,
    rk4_unstable,
    tolerance_problems,
)

if TYPE_CHECKING:
    from pendulum.simulation._metrics import Metrics

__all__ = ["MAX_ANGLE", "METHODS", "Trajectory", "check_track_limit", "rk4_grid", "simulate", "wrap_angle"]

#: Integration methods accepted by :func:`simulate`.
METHODS = ("cvodes", "rk4", *ADAPTIVE_METHODS)

# Why an adaptive run stopped, by its status (see pendulum.simulation._adaptive.RUN_STATUSES).
_ADAPTIVE_FAILURES = {
    "non-finite": "the state or its derivative became non-finite",
    "max_steps": "max_steps = {max_steps} steps were not enough",
    "step_too_small": "the step size fell below the resolution of t",
}
# What to change after a failed run, in the API's names (a SimulationError keeps the parts of its message as
# attributes, so that the command line can name its own options instead: it has no max_steps).
_REMEDIES = {
    "max_steps": "raise max_steps, loosen rtol/atol or shorten t_final",
    None: "try other gains or initial state, a shorter t_final, or looser tolerances",
}

#: Largest |theta0| accepted, rad: beyond it float64 resolves the angle worse than 1e-10 rad.
MAX_ANGLE = 1e6

_N = len(STATE_NAMES)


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


class _ComputedOnce:
    """A dataclass field given either as an array or as a zero-argument callable that computes it.

    The callable is called on the first access, and its result kept (the
    force of a run costs about as much to evaluate at 2001 outputs as 10 % of
    the run: a caller that reads only the states does not pay for it).
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = "_" + name

    def __get__(self, instance, owner=None):
        if instance is None:  # class access: no default, the field is required
            raise AttributeError(self._slot[1:])
        value = instance.__dict__[self._slot]
        if callable(value):
            value = np.asarray(value())
            instance.__dict__[self._slot] = value
        return value

    def __set__(self, instance, value) -> None:
        instance.__dict__[self._slot] = value


@dataclass(frozen=True, eq=False, kw_only=True)  # holds arrays: compare fields explicitly
class Trajectory:
    """One simulated run of the closed loop.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Output times, s, from 0 to ``t_final`` (for a run that left the
        track, the output times before the event and then the event time).
    states : numpy.ndarray, shape (N, 4)
        Columns ``[x, theta, xdot, thetadot]`` in m, rad, m/s, rad/s.
        ``theta`` is continuous (not wrapped): a full turn adds 2 pi.
    u : numpy.ndarray, shape (N,)
        Control force of the controller at each output time, N (evaluated
        on first access; the constructor takes the array or a zero-argument
        callable that returns it).
    params : Params
        The plant.
    controller : Controller
        The law and its gains.
    method : str
        ``"cvodes"``, ``"rk4"``, ``"dopri5"``, ``"dop853"`` or ``"auto"``.
    u_max : float or None
        The force limit the run was simulated under, N (None: none).
    status : str
        ``"ok"``; ``"off-track"`` if the cart left the track ``|x| <= x_max``
        (the trajectory then ends at the event, on the track's edge);
        ``"inaccurate"`` if the run was made at settings that cannot give a
        meaningful result (a tolerance above
        :data:`pendulum.simulation.MAX_TOLERANCE`, an RK4 step beyond the
        stability limit of the closed loop): see :attr:`warnings`.
    x_max : float or None
        The track's half-length the run was simulated on, m (None: no track).
    info : dict
        Solver statistics (CVODES, DOPRI5, DOP853: steps ``nsteps``, RHS
        evaluations ``nfevals``, error-test failures ``netfails``; RK4: the
        step used and the number of steps); ``"warnings"``, the messages of
        the :class:`~pendulum.simulation.AccuracyWarning` of the run, if any.

    Examples
    --------
    >>> import numpy as np
    >>> traj = simulate([0.01, np.pi, 0, 0], 5.0, n_points=501)
    >>> float(traj.t[-1]), traj.states.shape, traj.u.shape
    (5.0, (501, 4), (501,))
    """

    t: np.ndarray
    states: np.ndarray
    u: np.ndarray = _ComputedOnce()
    params: Params
    controller: Controller
    method: str
    info: dict = field(default_factory=dict, compare=False)
    u_max: float | None = None
    status: str = "ok"
    x_max: float | None = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_u"] = self.u  # pickle the force, not the callable that computes it
        return state

    def __repr__(self) -> str:
        # Short: the run in one line, not its arrays (a 20 s run printed 2001 x 4 numbers)
        limits = "".join(
            f", {name}={value:g}" for name, value in (("u_max", self.u_max), ("x_max", self.x_max)) if value is not None
        )
        return (
            f"Trajectory(method={self.method!r}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, n_points={self.t.size}, "
            f"status={self.status!r}{limits}, controller={type(self.controller).__name__})"
        )

    @property
    def warnings(self) -> tuple[str, ...]:
        """The messages of the run's :class:`~pendulum.simulation.AccuracyWarning` (empty if none)."""
        return tuple(self.info.get("warnings", ()))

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
        """The metrics of this run; see :func:`pendulum.simulation.compute_metrics` for definitions and options.

        Examples
        --------
        >>> traj = simulate([0.01, 3.141592653589793, 0, 0], 20.0)
        >>> m = traj.metrics()
        >>> bool(m.swing_up_time < 2.0)
        True
        """
        from pendulum.simulation._metrics import compute_metrics

        return compute_metrics(self.t, self.states, self.u, x_ref=self.controller.x_ref, **options)


def check_angles(states: np.ndarray, name: str = "x0") -> None:
    """ValueError naming ``name`` if an initial angle of the (4,) or (B, 4) states is beyond :data:`MAX_ANGLE`
    (the one check of simulate and simulate_batch)."""
    theta = np.abs(np.atleast_2d(states)[:, STATE_NAMES.index("theta")])
    if theta.size and theta.max() > MAX_ANGLE:
        worst = float(np.atleast_2d(states)[int(np.argmax(theta)), STATE_NAMES.index("theta")])
        raise ValueError(
            f"{name}: theta = {worst:.6g} rad is beyond {MAX_ANGLE:g} rad, where float64 no longer "
            "resolves the angle; wrap it into [-pi, pi) first (pendulum.wrap_angle)"
        )


def _x0(x0) -> np.ndarray:
    array = finite_array("x0", x0, f"of shape ({_N},)")
    if array.shape != (_N,):
        raise ValueError(f"x0 must have shape ({_N},) ordered [{', '.join(STATE_NAMES)}], got shape {array.shape}")
    check_angles(array)
    return np.array(array, dtype=float, order="C")  # a contiguous copy, safe to hand to CasADi buffers


def _positive(name: str, value) -> float:
    value = real_number("simulate", name, value)
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return value


def _n_points(n_points) -> int:
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    check_output_size(1, int(n_points))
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

    Raises
    ------
    ValueError
        If the run would take more than :data:`pendulum.simulation.MAX_RK4_STEPS` steps.

    Examples
    --------
    >>> rk4_grid(10.0, 2, 1e-3)
    (10000, 0.001)
    >>> rk4_grid(1.0, 4, 0.1)[0]
    4
    """
    check_steps(t_final, dt)
    interval = t_final / (n_points - 1)
    steps = max(1, math.ceil(interval / dt * (1 - 1e-12)))
    return steps, interval / steps


def rk4_stability_problem(
    loop: ClosedLoop, state0: np.ndarray, gains: np.ndarray, plant: np.ndarray, h: float, x_ref: float
) -> str | None:
    """The message when the RK4 step is beyond the stability limit of a mode near the run, else None.

    The modes are the eigenvalues of the closed-loop Jacobian (CasADi's algorithmic differentiation) at
    the initial state and at the upright and hanging states at ``x_ref``; see :func:`rk4_unstable`.
    """
    points = np.array([state0, [x_ref, 0.0, 0.0, 0.0], [x_ref, math.pi, 0.0, 0.0]])
    with np.errstate(all="ignore"):
        (jacobians,) = evaluate_function(loop.jacobian, points, gains, plant)
        bad, largest, fastest = rk4_unstable(jacobians, h)
    if not bad.any():
        return None
    return (
        f"RK4 step h = {h:.3g} s is beyond the stability limit {largest:.3g} s of the "
        f"fastest mode near this run (|lambda| = {fastest:.3g} 1/s); the result may be meaningless: "
        "use a smaller dt"
    )


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _cvodes(loop: ClosedLoop, t_final: float, n_points: int, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES on the composed closed loop with the output grid baked in; one per configuration."""
    k = loop.n_gains
    x, p = ca.SX.sym("x", _N), ca.SX.sym("p", k + loop.rhs.nnz_in(2))  # p = [gains (k), params]
    grid = np.linspace(0.0, t_final, n_points)[1:]
    return ca.integrator(
        "pendulum_cvodes", "cvodes", {"x": x, "p": p, "ode": loop.rhs(x, p[:k], p[k:])}, 0.0, list(grid),
        _cvodes_options(rtol, atol, max_steps),
    )  # fmt: skip


def _cvodes_options(rtol: float, atol: float, max_steps: int) -> dict:
    """The options of every CVODES integrator here."""
    return {
        "reltol": rtol,
        "abstol": atol,
        "max_num_steps": max_steps,
        "disable_internal_warnings": True,
        "show_eval_warnings": False,  # a non-finite state is reported once, as a SimulationError
    }


@lru_cache(maxsize=128)
def _cvodes_span(loop: ClosedLoop, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES over one span of any length T: the ODE in s = t / T on [0, 1], T the last parameter.

    So that the track event of a CVODES run can be located inside an output interval by root finding
    over T, with one integrator (a CasADi integrator has its output times built in)."""
    k = loop.n_gains
    x, p = ca.SX.sym("x", _N), ca.SX.sym("p", k + loop.rhs.nnz_in(2) + 1)  # p = [gains, params, T]
    ode = p[-1] * loop.rhs(x, p[:k], p[k:-1])
    options = _cvodes_options(rtol, atol, max_steps)
    return ca.integrator("pendulum_cvodes_span", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, 1.0, options)


# Output intervals of one CVODES integrator.  A CasADi integrator keeps its output grid and builds its
# output buffers in the grid's size (about 145 bytes per output time at its peak, 62 kept: a 2e6-point run
# took 290 MB to build its integrator), so a longer run is integrated in spans of this many output
# intervals, each from the last state of the one before (CVODES restarts there).
_CVODES_CHUNK = 65_536


@lru_cache(maxsize=16)
def _cvodes_chunk(loop: ClosedLoop, outputs: int, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES over a span of ``outputs`` equal output intervals of any total length T: the ODE in s = t / T
    on [0, 1], output at s = j / outputs, T the last parameter."""
    k = loop.n_gains
    x, p = ca.SX.sym("x", _N), ca.SX.sym("p", k + loop.rhs.nnz_in(2) + 1)  # p = [gains, params, T]
    grid = [j / outputs for j in range(1, outputs + 1)]
    ode = p[-1] * loop.rhs(x, p[:k], p[k:-1])
    options = _cvodes_options(rtol, atol, max_steps)
    return ca.integrator("pendulum_cvodes_chunk", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, grid, options)


def _cvodes_run(
    loop: ClosedLoop, t_final: float, state0: np.ndarray, gains: np.ndarray, plant: np.ndarray, rtol: float,
    atol: float, max_steps: int, out: np.ndarray,
) -> dict:  # fmt: skip
    """CVODES from t = 0 over ``out.shape[0]`` equal output intervals to ``t_final``, into ``out`` (n_out, 4);
    the solver's statistics, or a SimulationError at the time reached."""
    n_out = out.shape[0]
    if n_out <= _CVODES_CHUNK:
        spans = [(0, n_out, _cvodes(loop, t_final, n_out + 1, rtol, atol, max_steps), None)]
    else:
        interval = t_final / n_out
        spans = [
            (a, min(n_out, a + _CVODES_CHUNK), None, (min(n_out, a + _CVODES_CHUNK) - a) * interval)
            for a in range(0, n_out, _CVODES_CHUNK)
        ]
    base = np.concatenate([gains, plant])
    totals = dict.fromkeys(("nsteps", "nfevals", "netfails"), 0)
    start_state = state0
    for a, b, integrator, length in spans:
        if integrator is None:
            integrator = _cvodes_chunk(loop, b - a, rtol, atol, max_steps)
        # Evaluate through a CasADi buffer: CVODES writes the (4, n) column-major output straight into the
        # rows of `out` (row-major (n, 4)), with no DM conversions.
        buffer, run = integrator.buffer()
        p_vector = base if length is None else np.append(base, length)
        buffer.set_arg(0, memoryview(start_state))
        buffer.set_arg(2, memoryview(p_vector))
        buffer.set_res(0, memoryview(out[a:b]))
        try:
            run()
        except RuntimeError as error:
            found = re.search(r'returned "(\w+)"', str(error))
            reason = f"CVODES returned {found.group(1)}" if found else str(error).splitlines()[-1]
            if found and "RHSFUNC" in found.group(1):  # the closed loop evaluated to NaN/inf (a failed law)
                reason = f"the state or its derivative became non-finite ({reason})"
            tcur = float(buffer.stats().get("tcur", 0.0))  # the last output time reached
            t_reached = tcur if length is None else a * (t_final / n_out) + tcur * length
            raise _failure(reason, t_reached, t_final, "CVODES") from None
        stats = buffer.stats()
        for key in totals:
            totals[key] += stats[key]
        start_state = out[b - 1].copy()
    return totals


# Points at which a CVODES output interval that may hold a track crossing is sampled (as the adaptive
# driver samples its steps), and the Illinois iterations of the crossing's time.
_TRACK_SAMPLES, _TRACK_ITERATIONS = 8, 60


def _cvodes_track_event(
    loop: ClosedLoop, t: np.ndarray, states: np.ndarray, gains: np.ndarray, plant: np.ndarray, x_max: float,
    rtol: float, atol: float, max_steps: int,
) -> tuple[float, np.ndarray] | None:  # fmt: skip
    """Where a CVODES run first leaves the track ``|x| <= x_max``, or None.

    An output interval is searched when its end is off the track or when the cubic Hermite bound
    ``max(|x0|, |x1|) + 4/27 h (|xdot0| + |xdot1|)`` of x over it, with a safety factor of 3, reaches
    ``x_max`` (the adaptive driver's rule); the first such interval with a sampled point off the track
    brackets the crossing, which the Illinois method locates by integrating from the interval's start for
    a trial duration (:func:`_cvodes_span`), to 1e-14 s or 60 iterations."""
    x, xdot = np.abs(states[:, 0]), np.abs(states[:, 2])
    h = np.diff(t)
    bound = np.maximum(x[:-1], x[1:]) + 3.0 * 4.0 / 27.0 * h * (xdot[:-1] + xdot[1:])
    suspects = np.flatnonzero((x[1:] > x_max) | (bound >= x_max))
    if suspects.size == 0:
        return None
    span = _cvodes_span(loop, rtol, atol, max_steps)
    base = np.concatenate([gains, plant])

    def state_after(i: int, duration: float) -> np.ndarray:
        if duration == 0.0:
            return states[i]
        return np.asarray(span(x0=states[i], p=np.append(base, duration))["xf"]).ravel()

    for i in suspects:
        lo, x_lo = 0.0, states[i]
        hi = x_hi = None
        for k in range(1, _TRACK_SAMPLES + 1):
            trial = h[i] * k / _TRACK_SAMPLES
            point = states[i + 1] if k == _TRACK_SAMPLES else state_after(i, trial)
            if not abs(point[0]) <= x_max:
                hi, x_hi = trial, point
                break
            lo, x_lo = trial, point
        if hi is None:
            continue
        side = 1.0 if x_hi[0] > 0 else -1.0
        g_lo, g_hi = side * x_lo[0] - x_max, side * x_hi[0] - x_max  # g_lo <= 0 < g_hi
        kept = 0
        for _ in range(_TRACK_ITERATIONS):
            if hi - lo <= 1e-14:
                break
            trial = hi - g_hi * (hi - lo) / (g_hi - g_lo)
            if not lo < trial < hi:
                trial = 0.5 * (lo + hi)
            point = state_after(i, trial)
            g = side * point[0] - x_max
            if g <= 0.0:
                lo, x_lo, g_lo = trial, point, g
                g_hi = 0.5 * g_hi if kept == 1 else g_hi
                kept = 1
            else:
                hi, x_hi, g_hi = trial, point, g
                g_lo = 0.5 * g_lo if kept == -1 else g_lo
                kept = -1
        if -g_lo < g_hi and lo > 0.0:
            return float(t[i] + lo), x_lo
        return float(t[i] + hi), x_hi
    return None


# Rows per call of evaluate_function in force_along: it materialises the shared gains and plant once per
# row (12 numbers, 3x the state), so a long run is evaluated in pieces of this many rows.
_FORCE_ROWS = 65_536


def force_along(force: ca.Function, states: np.ndarray, gains: np.ndarray, plants: np.ndarray) -> np.ndarray:
    """The force (B, N) of a closed loop's ``force`` Function along states (B, N, 4) of runs with gains (B, k) and
    plants (B, 6), evaluated in pieces of at most 65,536 rows (so the temporaries stay small)."""
    batch, n = states.shape[:2]
    u = np.empty((batch, n))
    runs = max(1, _FORCE_ROWS // n)
    for a in range(0, batch, runs):
        b = min(batch, a + runs)
        if b - a == 1:
            for start in range(0, n, _FORCE_ROWS):
                rows = states[a, start : start + _FORCE_ROWS]
                (v,) = evaluate_function(force, rows, gains[a], plants[a])
                u[a, start : start + rows.shape[0]] = v.reshape(-1)
        else:
            (v,) = evaluate_function(
                force, states[a:b].reshape(-1, _N), np.repeat(gains[a:b], n, axis=0), np.repeat(plants[a:b], n, axis=0)
            )
            u[a:b] = v.reshape(b - a, n)
    return u


# Output intervals per call of the RK4 graph of one run.  CasADi's mapaccum over N outputs costs memory and
# build time in N (one call over 2e6 outputs: 7 GB and 40 s), so a longer run is integrated in calls of this
# many outputs, each starting from the last state of the one before (the same steps, bit for bit).
_RK4_CHUNK = 4096


def _rk4_chunks(
    loop: ClosedLoop, steps: int, state0: np.ndarray, gains: np.ndarray, plant: np.ndarray, h: float,
    x_max: float | None, out: np.ndarray,
) -> np.ndarray | None:  # fmt: skip
    """RK4 over ``out.shape[0]`` output intervals of ``steps`` steps each, into ``out`` (n_out, 4), in chunks.

    With ``x_max``, the tracked graph (a run stops at the track's edge; later outputs repeat the state after
    the crossing step) and the event record ``[off, steps, x_prev]`` of the whole run, for :func:`track_events`;
    else None."""
    n_out, done, taken = out.shape[0], 0, 0.0
    state, record = state0, None
    while done < n_out:
        k = min(_RK4_CHUNK, n_out - done)
        if x_max is None:
            out[done : done + k] = np.asarray(rk4_graph(loop, steps, k)(state, gains, plant, h)).T
        else:
            X, E = rk4_graph(loop, steps, k, track=True)(state, gains, plant, h, x_max)
            out[done : done + k] = np.asarray(X).T
            record = np.asarray(E).ravel().copy()
            record[1] += taken
            taken = record[1]
            if record[0] == 1:  # off the track: the state is frozen from here on
                out[done + k :] = out[done + k - 1]
                return record
        state = out[done + k - 1].copy()
        done += k
    return record


def check_force_limit(u_max, owner: str = "simulate") -> float | None:
    """``u_max`` as a positive finite float (N), or None; else ValueError naming ``owner.u_max``."""
    return limit(owner, "u_max", u_max, unit="N", allow_inf=False)


def check_track_limit(x_max, owner: str = "simulate") -> float | None:
    """``x_max`` as a positive float, or None for no track (also for ``math.inf``); else ValueError naming it.

    Parameters
    ----------
    x_max : float or None
        Half-length of the track, centred at x = 0, m.
    owner : str
        The function that takes it, for the message (``"simulate"``).

    Returns
    -------
    float or None

    Raises
    ------
    ValueError
        If ``x_max`` is not a real number (a bool or a string is not), or is NaN, zero or negative.

    Examples
    --------
    >>> check_track_limit(0.5), check_track_limit(None), check_track_limit(math.inf)
    (0.5, None, None)
    """
    value = limit(owner, "x_max", x_max, unit="m", allow_inf=True)
    return None if value == math.inf else value


def _until_event(t: np.ndarray, states: np.ndarray, t_event: float, state_event: np.ndarray):
    """The output times and states before ``t_event``, then the event itself as the last sample."""
    keep = int(np.searchsorted(t, t_event, side="left"))
    return np.append(t[:keep], t_event), np.concatenate([states[:keep], state_event[None, :]])


def _failure(message: str, t_reached: float, t_final: float, method: str, cause: str | None = None) -> SimulationError:
    """The SimulationError of a failed run; ``where``, ``reason`` and ``cause`` (``"max_steps"`` or None) are kept
    as attributes."""
    where = f"{method} integration failed at t = {t_reached:.6g} s (of {t_final:g} s)"
    error = SimulationError(f"{where}: {message}; {_REMEDIES[cause]}", t_reached)
    error.where, error.reason, error.cause = where, message, cause
    return error


def _only_for(method: str, **given) -> None:
    """Reject options that the chosen method would silently ignore."""
    ignored = [name for name, value in given.items() if value is not None]
    if ignored:
        other = "method='rk4' only" if method != "rk4" else "method='cvodes' only (or 'auto', 'dopri5', 'dop853')"
        raise ValueError(
            f"{', '.join(ignored)} {'applies' if len(ignored) == 1 else 'apply'} to {other}; "
            f"method='{method}' would ignore {'it' if len(ignored) == 1 else 'them'}"
        )


def simulate(
    x0,
    t_final: float,
    *,
    params: Params = Params(),
    controller: Controller = Unified(),
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    n_points: int = 2001,
    dt: float | None = None,
    max_steps: int = 100_000,
    u_max: float | None = None,
    x_max: float | None = None,
) -> Trajectory:
    """Simulate the pendulum on a cart under a controller (default: the paper's law (9)).

    Parameters
    ----------
    x0 : array_like, shape (4,)
        Initial state ``[x, theta, xdot, thetadot]`` (m, rad, m/s, rad/s);
        theta = 0 is upright, pi hanging down; ``|theta| <= 1e6``.
    t_final : float
        End time, s (> 0).
    params : Params
        The plant (default: the paper's).
    controller : Controller
        Any controller (default: law (9) with the paper's gains, x_ref = 0).
    method : {None, "auto", "dop853", "dopri5", "cvodes", "rk4"}
        None (the default): ``"auto"`` where a C compiler is found (at equal
        accuracy the fastest here, see the README's benchmarks), else
        ``"cvodes"``; the method used is ``Trajectory.method``.
        ``"auto"``: DOP853 while the run is not stiff, SciPy's variable-order
        BDF (exact Jacobian) where it is, as DOP853's own stages detect it
        (``info["njevals"]`` counts the Jacobians); until it first switches
        it takes exactly DOP853's steps.
        ``"cvodes"``: variable-step BDF with error control ``rtol``/``atol``,
        for stiff cases.
        ``"rk4"``: fixed-step classical Runge-Kutta with step ``dt`` (or
        slightly less, see :func:`rk4_grid`).
        ``"dopri5"``, ``"dop853"``: adaptive explicit Runge-Kutta pairs of
        order 5(4) and 8(5,3) in compiled C with error control
        ``rtol``/``atol``, the output times reached by dense output (see
        :func:`pendulum.simulation.integrate_adaptive`); they need a C compiler.
    rtol, atol : float, optional
        Relative and absolute tolerances (> 0; default 1e-8 each), with
        SciPy's meaning for ``"dopri5"``/``"dop853"``/``"auto"`` (``rtol`` at least
        2.2e-14).  Not for ``"rk4"``.
    n_points : int
        Number of output times, evenly spaced over [0, t_final] (>= 2).
    dt : float, optional
        RK4 step, s (> 0; default 1e-3).  Only for ``"rk4"``.
    max_steps : int
        Step limit: for ``"cvodes"`` between two output times, for
        ``"dopri5"``/``"dop853"``/``"auto"`` over the whole run (accepted and rejected
        steps).  Not used by ``"rk4"``.
    u_max : float, optional
        Force limit, N (> 0): the controller's force is clipped to
        ``[-u_max, u_max]`` in the composed closed loop, so the saturated law
        is what is simulated (and ``Trajectory.u`` is the clipped force).
    x_max : float, optional
        Half-length of the track, centred at x = 0, m (> 0; None or
        ``math.inf``: no track).  A run whose cart first reaches ``|x| >
        x_max`` does not raise: it ends there, with ``Trajectory.status ==
        "off-track"``, its output times before the event and then the event
        time, and its last state on the edge.  ``"dopri5"``/``"dop853"``/``"auto"``
        locate the event in the step by dense output (see
        :func:`pendulum.simulation.integrate_adaptive`); ``"rk4"`` checks
        after each step and locates the crossing within the step by cubic
        Hermite interpolation (:func:`pendulum.simulation.track_events`), so
        an excursion shorter than one step is not seen; ``"cvodes"`` searches
        each output interval whose end is off the track or whose cubic
        Hermite bound of x reaches it, and locates the crossing by root
        finding over the length of a CVODES integration from the interval's
        start (the same sampling rule as the adaptive methods).

    Returns
    -------
    Trajectory
        Times, states (theta not wrapped) and control force.

    Raises
    ------
    TypeError
        If ``params`` is not a Params or ``controller`` is not a controller.
    ValueError
        If ``x0`` is not 4 finite numbers, ``t_final``, ``dt``, ``rtol`` or
        ``atol`` is not positive, ``n_points < 2``, the method is unknown, an
        option is given that the method ignores, ``x_max`` is not positive,
        is below ``|x0[0]|``, or the run exceeds a size
        limit (:data:`pendulum.simulation.MAX_OUTPUT_VALUES`,
        :data:`pendulum.simulation.MAX_RK4_STEPS`).
    SimulationError
        If the integration fails (for ``"dopri5"``/``"dop853"``/``"auto"`` also when it
        needs more than ``max_steps`` steps) or a state becomes non-finite;
        the message and ``error.t_reached`` give the last time reached.
    CompilerError
        For ``"dopri5"``/``"dop853"``/``"auto"`` asked for explicitly, if no C
        compiler is found or it fails.  With the default method (None), a
        compile that fails (a full disk, an unwritable cache, a broken
        compiler) warns (RuntimeWarning, saying why) and the run uses
        ``"cvodes"``.

    Warns
    -----
    AccuracyWarning
        When ``rtol`` or ``atol`` is above :data:`pendulum.simulation.MAX_TOLERANCE`
        (1e-2), or, with ``"rk4"``, when the step is beyond the stability limit
        of a mode of the closed loop near the run (at the initial state, upright
        or hanging at ``x_ref``: RK4's amplification ``|R(h lambda)|`` above 1
        on a stable mode, or ``|h lambda| > 2.785`` on any other).  The run is
        still made; its status is then ``"inaccurate"`` (unless it left the track)
        and ``Trajectory.warnings`` holds the messages.

    Examples
    --------
    Case 1 of the paper: from hanging down, swing up and balance at x = 0.

    >>> import numpy as np
    >>> traj = simulate([0.01, np.pi, 0, 0], 20.0, rtol=1e-10, atol=1e-10)
    >>> traj.states.shape
    (2001, 4)
    >>> bool(abs(traj.theta_wrapped[-1]) < 1e-2)
    True

    The same run with the adaptive DOP853 in compiled C:

    >>> fast = simulate([0.01, np.pi, 0, 0], 20.0, method="dop853", rtol=1e-10, atol=1e-10)
    >>> bool(np.abs(fast.states - traj.states).max() < 1e-4), fast.info["nsteps"] < 2000
    (True, True)

    On a track of half-length 0.5 m the swing-up of case 1 takes the cart off it:

    >>> short = simulate([0.01, np.pi, 0, 0], 20.0, method="dop853", x_max=0.5)
    >>> short.status, round(float(short.t[-1]), 4), round(float(short.x[-1]), 9)
    ('off-track', 0.2574, 0.5)
    """
    defaulted = method is None
    if method is None:
        method = "auto" if _available_compiler() is not None else "cvodes"
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    params, controller = check_params(params), check_controller(controller)
    state0 = _x0(x0)
    t_final = _positive("t_final", t_final)
    n_points = _n_points(n_points)
    u_max = check_force_limit(u_max)
    x_max = check_track_limit(x_max)
    if x_max is not None and abs(state0[0]) > x_max:
        raise ValueError(f"x0: the cart starts off the track, |x| = {abs(state0[0]):g} m > x_max = {x_max:g} m")
    loop = closed_loop_of(controller, u_max=u_max)
    gains, plant = np.asarray(controller.vector(), dtype=float), params.vector()
    event = None  # (t, state) where the cart left the track
    problems: list[str] = []  # settings at which the result cannot be trusted (status "inaccurate")
    t = np.arange(n_points, dtype=float)  # np.linspace(0, t_final, n_points) to the bit, without its overhead
    t *= t_final / (n_points - 1)
    t[-1] = t_final
    states = np.empty((n_points, _N))
    states[0] = state0
    if method != "rk4":
        _only_for(method, dt=dt)
        rtol = 1e-8 if rtol is None else _positive("rtol", rtol)
        atol = 1e-8 if atol is None else _positive("atol", atol)
        max_steps = check_max_steps(max_steps)
        problems += tolerance_problems(rtol, atol)
        for problem in problems:  # before the run, which may fail because of them
            warnings.warn(problem, AccuracyWarning, stacklevel=2)
    if method in ADAPTIVE_METHODS:
        try:
            compiler = _compiler_for(method)
            _adaptive._library(loop, compiler)  # compiled (or loaded) here, so that the default can fall back
        except CompilerError as error:
            if not defaulted:
                raise
            warnings.warn(
                f"pendulum: the default method 'auto' needs compiled C, and {error}; this run uses "
                "method='cvodes' instead (pass method='cvodes' to choose it, or fix the cause to get 'auto')",
                RuntimeWarning,
                stacklevel=2,
            )
            method = "cvodes"
    if method in ADAPTIVE_METHODS:
        runs = _run_one(
            loop, compiler, method, state0, gains, plant, t[1:], rtol, atol, int(max_steps),
            math.inf if x_max is None else x_max, out=states[1:],
        )  # fmt: skip
        status = str(runs.status[0])
        if status == "off-track":
            event = (float(runs.t_reached[0]), runs.final[0])
        elif status != "ok":
            reason = _ADAPTIVE_FAILURES[status].format(max_steps=max_steps)
            cause = "max_steps" if status == "max_steps" else None
            raise _failure(reason, float(runs.t_reached[0]), t_final, method.upper(), cause)
        info = {"nsteps": int(runs.accepted[0]), "nfevals": int(runs.evaluations[0]), "netfails": int(runs.rejected[0])}
        if method == "auto":
            info["njevals"] = int(runs.jacobians[0])
    elif method == "cvodes":
        info = _cvodes_run(loop, t_final, state0, gains, plant, rtol, atol, int(max_steps), out=states[1:])
        if x_max is not None and np.isfinite(states).all():
            event = _cvodes_track_event(loop, t, states, gains, plant, x_max, rtol, atol, int(max_steps))
    else:
        _only_for(method, rtol=rtol, atol=atol)
        dt = 1e-3 if dt is None else _positive("dt", dt)
        steps, h = rk4_grid(t_final, n_points, dt)
        problem = rk4_stability_problem(loop, state0, gains, plant, h, controller.x_ref)
        if problem is not None:
            problems.append(problem)
            warnings.warn(problem, AccuracyWarning, stacklevel=2)
        with np.errstate(all="ignore"):
            record = _rk4_chunks(loop, steps, state0, gains, plant, h, x_max, out=states[1:])
            if x_max is not None:
                t_off, state_off = track_events(loop, record[None], states[-1:], gains[None], plant[None], h, x_max)
                if not math.isnan(t_off[0]):
                    event = (float(t_off[0]), state_off[0])
        info = {"h": h, "steps": steps * (n_points - 1)}
    if problems:
        info["warnings"] = problems
    if event is not None:
        t, states = _until_event(t, states, *event)
    if not np.isfinite(states).all():  # (the row-wise test only when needed: it costs ~40 us on 2001 rows)
        first_bad = int(np.argmin(np.isfinite(states).all(axis=1)))
        raise _failure(
            "the state or its derivative became non-finite", float(t[first_bad - 1]), t_final, method.upper()
        )
    if method in ADAPTIVE_METHODS and states.shape[0] <= _FORCE_ROWS:  # by the same compiled library, when read
        frozen = states.copy()  # (a copy is 4 times the force: only for short runs)
        u = lambda: _force(loop, compiler, frozen, gains, plant)  # noqa: E731
    elif method in ADAPTIVE_METHODS:
        u = _force(loop, compiler, states, gains, plant)
    else:
        u = force_along(loop.force, states[None], gains[None], plant[None])[0]
    return Trajectory(
        t=t,
        states=states,
        u=u,
        params=params,
        controller=controller,
        method=method,
        info=info,
        u_max=u_max,
        status="off-track" if event is not None else "inaccurate" if problems else "ok",
        x_max=x_max,
    )
