"""Single runs of any closed loop: :func:`simulate` and the :class:`Trajectory` it returns.

The right-hand side is the composed closed loop ``f(x, u(x))`` of the controller
(:func:`pendulum.model.closed_loop_of`); nothing here re-derives the model.  The method is one object of
:data:`pendulum.simulation.METHODS`, the default :func:`~pendulum.simulation.default_method` (as for
batches); a run is integrated by the same driver as a batch of one (:mod:`pendulum.simulation._driver`)
and ends with one of the statuses of :data:`pendulum.simulation.STATUSES`, and a message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, limit
from pendulum.errors import InputError, InputTypeError
from pendulum.model import (
    STATE_NAMES,
    ClosedLoop,
    Controller,
    Params,
    Plant,
    Roles,
    Unified,
    check_controller,
    check_plants_match,
    closed_loop_of,
    evaluate_function,
    is_sampled_only,
    plant_of,
)
from pendulum.simulation import _adaptive
from pendulum.simulation._driver import drive
from pendulum.simulation._limits import check_output_size
from pendulum.simulation._methods import Method, Runs, default_method, method_named
from pendulum.simulation._methods._base import positive
from pendulum.simulation._status import Tolerance, diagnose, status_message, status_of, wrap_angle

if TYPE_CHECKING:
    from pendulum.simulation._metrics import Metrics

__all__ = ["MAX_ANGLE", "Trajectory", "check_track_limit", "simulate", "wrap_angle"]

#: Largest |theta0| accepted, rad: beyond it float64 resolves the angle worse than 1e-10 rad.
MAX_ANGLE = 1e6

_N = len(STATE_NAMES)
_ITHETA = STATE_NAMES.index("theta")
# Output grids of at most this many points are remembered (output_times).
_CACHED_GRID_POINTS = 100_001


_REQUIRED = object()


class _ComputedOnce:
    """A dataclass field given either as its value or as a zero-argument callable that computes it.

    The callable is called on the first access, and its result (through ``convert``) kept: the force of a run
    costs about as much to evaluate at 2001 outputs as 10 % of the run, and its message a few microseconds, so a
    caller that reads only the states pays for neither.
    """

    def __init__(self, convert=np.asarray, default=_REQUIRED) -> None:
        self._convert, self._default = convert, default

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = "_" + name

    def __get__(self, instance, owner=None):
        if instance is None:  # class access: the dataclass's default, if the field has one
            if self._default is _REQUIRED:
                raise AttributeError(self._slot[1:])
            return self._default
        value = instance.__dict__[self._slot]
        if callable(value):
            value = self._convert(value())
            instance.__dict__[self._slot] = value
        return value

    def __set__(self, instance, value) -> None:
        instance.__dict__[self._slot] = value


@dataclass(frozen=True, eq=False, kw_only=True, init=False)  # holds arrays: compare fields explicitly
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
        Another plant's run has that plant's state (:attr:`plant`,
        ``plant.state_names``; :meth:`coordinate` reads one by name).
        From :func:`simulate`, ``t`` and ``states`` are read-only (the force
        and the message are computed from them when first read); copy them
        to change them.
    u : numpy.ndarray, shape (N,)
        Control force of the controller at each output time, N (evaluated
        on first access; the constructor takes the array or a zero-argument
        callable that returns it).
    params : Params
        The plant's parameters (any plant's: they say which, :attr:`plant`).
    controller : Controller
        The law and its gains.
    method : str
        ``"cvodes"``, ``"rk4"``, ``"dopri5"``, ``"dop853"`` or ``"auto"``.
    u_max : float or None
        The force limit the run was simulated under, N (None: none).
    status : str
        How the run ended, one of :data:`pendulum.simulation.STATUSES`:
        ``"converged"``, ``"unsettled"``, ``"diverged"``, ``"non-finite"``,
        ``"off-track"``, ``"failed"`` or ``"inaccurate"``; :attr:`message`
        says what it means for this run and what to change.  A run that
        stopped before ``t_final`` (diverged, non-finite, off-track, failed)
        ends there: its output times before the stop, then the stop itself.
    message : str
        One sentence on how the run ended, with the remedy that fits (formed
        when first read; the constructor takes the string or a zero-argument
        callable that returns it).
    tolerance : Tolerance
        The thresholds that classified the end of the run.
    x_max : float or None
        The track's half-length the run was simulated on, m (None: no track).
    info : dict
        Solver statistics (adaptive methods and CVODES: steps ``nsteps``, RHS
        evaluations ``nfevals``, error-test failures ``netfails``, and for
        ``"bdf"``/``"auto"`` Jacobian evaluations ``njevals``; RK4: the step
        ``h`` used and the number of ``steps``); ``t_reached``, where the run
        stopped; ``"warnings"``, the messages of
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
    status: str = "converged"
    x_max: float | None = None
    message: str = _ComputedOnce(convert=str, default="")
    tolerance: Tolerance = Tolerance()
    # The run's accepted steps and dense-output samples (t, states), or a zero-argument callable that integrates
    # them (None: the method has none; the metrics then come from the output grid).
    samples: tuple | None = field(default=None, repr=False, compare=False)

    def __init__(
        self, *, t: np.ndarray, states: np.ndarray, u, params: Params, controller: Controller, method: str,
        info: dict | None = None, u_max: float | None = None, status: str = "converged", x_max: float | None = None,
        message="", tolerance: Tolerance = Tolerance(), samples=None,
    ) -> None:  # fmt: skip
        # The fields above, set at once: the dataclass's own __init__ of a frozen class sets them one by one
        # through object.__setattr__ (6 us, a tenth of the Python of a run).  u and message go to their slots.
        self.__dict__.update(
            t=t, states=states, _u=u, params=params, controller=controller, method=method,
            info={} if info is None else info, u_max=u_max, status=status, x_max=x_max, _message=message,
            tolerance=tolerance, samples=samples,
        )  # fmt: skip

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_u"] = self.u  # pickle the force, not the callable that computes it
        state["_message"] = self.message  # and the message
        state["samples"] = self._samples()  # and the samples, not the run that integrates them
        return state

    @property
    def success(self) -> bool:
        """Whether the integration reached ``t_final`` (status converged, unsettled or inaccurate)."""
        return self.status in ("converged", "unsettled", "inaccurate")

    def describe(self, option: str = "") -> str:
        """:attr:`message`, with the settings its remedy names spelled as the API does (``option=""``) or as
        the command line does (``option="--"``: ``--max-steps``, ``--rtol``, ``--method auto``).

        Examples
        --------
        >>> traj = simulate([0.01, 3.141592653589793, 0, 0], 10.0, method="dop853", max_steps=10)
        >>> traj.describe(option="--").split("; ")[-1]
        'raise --max-steps, loosen --rtol/--atol or shorten --t-final'
        """
        info = self.info
        return status_message(
            self.status, info.get("stop", "ok"), t_reached=info.get("t_reached", float(self.t[-1])),
            t_final=info.get("t_final", float(self.t[-1])), final=self.states[-1], x_ref=float(self.controller.x_ref),
            tolerance=self.tolerance, method=self.method, max_steps=info.get("max_steps"), x_max=self.x_max,
            diagnosis=info.get("diagnosis"), detail=info.get("detail"), option=option,
            **_terms(plant_of(self.params)),
        )  # fmt: skip

    def _samples(self) -> tuple[np.ndarray, np.ndarray] | None:
        if callable(self.samples):
            object.__setattr__(self, "samples", self.samples())
        return self.samples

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
    def plant(self) -> Plant:
        """The plant of the run (its params')."""
        return plant_of(self.params)

    def coordinate(self, name: str) -> np.ndarray:
        """The column of the state named ``name`` (one of ``plant.state_names``).

        Examples
        --------
        >>> import pendulum
        >>> double = pendulum.plant("double_cartpole")
        >>> lqr = pendulum.LQR(params=double.Params(), Q=[1, 10, 10, 1, 1, 1], R=0.1)
        >>> run = simulate([0, 0.1, -0.1, 0, 0, 0], 10.0, params=double.Params(), controller=lqr)
        >>> run.status, abs(float(run.coordinate("theta2")[-1])) < 1e-3
        ('converged', True)
        """
        names = self.plant.state_names
        if name not in names:
            raise InputError(f"the {self.plant.name!r} plant has no state {name!r}; it has {', '.join(names)}")
        return self.states[:, names.index(name)]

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

        With an adaptive method they come from the run's accepted steps and its dense output (8 samples per
        step; peaks refined on a parabola through the samples around them), so they do not depend on
        ``n_points``; with CVODES and RK4 from the output grid.  ``Metrics.basis`` says which.

        Examples
        --------
        Case 1's peak force, at 11 output times as at 2001:

        >>> coarse = simulate([0.01, 3.141592653589793, 0, 0], 20.0, n_points=11).metrics()
        >>> fine = simulate([0.01, 3.141592653589793, 0, 0], 20.0, n_points=2001).metrics()
        >>> round(coarse.peak_u, 1) == round(fine.peak_u, 1), coarse.basis
        (True, 'steps')
        """
        from pendulum.simulation._metrics import compute_metrics, undefined_metrics

        samples = self._samples()
        if samples is None:
            if self.t.size < 2:
                return undefined_metrics("grid")
            roles = _terms(plant_of(self.params)).get("roles")
            return compute_metrics(self.t, self.states, self.u, x_ref=self.controller.x_ref, roles=roles, **options)
        loop = closed_loop_of(self.controller, u_max=self.u_max)
        gains = np.asarray(self.controller.vector(), dtype=float)
        return step_metrics(loop, *samples, gains, self.params.vector(), self.controller.x_ref, **options)


def _terms(plant: Plant) -> dict:
    """The keywords that read another plant's state as the cart-pole's (its roles, its track's name and unit) in
    the statuses, messages and metrics; none for the cart-pole (whose state is read as it is)."""
    known = _TERMS.get(plant)
    if known is not None:
        return known
    if plant.name == "cartpole" and plant.n_states == 4:
        terms = {}
    else:
        unit = "rad" if plant.track in plant.angles else "m"
        terms = {"roles": plant.roles, "track": (plant.track, unit)}
    _TERMS[plant] = terms
    return terms


_TERMS: dict[Plant, dict] = {}  # (a plant is hashed by identity)


def _roles(plant: Plant) -> Roles | None:
    return _terms(plant).get("roles")


def step_metrics(loop: ClosedLoop, t, states, gains, plant, x_ref: float, **options) -> Metrics:
    """The metrics (``basis="steps"``) of a run's samples (t, states) from its accepted steps and dense output,
    the force from the closed loop with that run's gains and plant (the one rule of Trajectory and BatchResult)."""
    from pendulum.simulation._metrics import compute_metrics, undefined_metrics

    if t.size < 2:
        return undefined_metrics("steps")
    with np.errstate(all="ignore"):
        u = force_along(loop.force, states[None], np.asarray(gains)[None], np.asarray(plant)[None])[0]
    return compute_metrics(t, states, u, x_ref=float(x_ref), basis="steps", roles=_roles(loop.plant), **options)


def check_angles(states: np.ndarray, name: str = "x0", plant: Plant | None = None) -> None:
    """ValueError naming ``name`` if an initial angle of the (n,) or (B, n) states is beyond :data:`MAX_ANGLE`
    (the one check of simulate and simulate_batch; ``plant``: whose angles, default the cart-pole's theta)."""
    names = STATE_NAMES if plant is None else plant.state_names
    angles = ("theta",) if plant is None else plant.angles
    rows = np.atleast_2d(states)
    for angle in angles:
        column = np.abs(rows[:, names.index(angle)])
        if column.size and column.max() > MAX_ANGLE:
            worst = float(rows[int(np.argmax(column)), names.index(angle)])
            raise InputError(
                f"{name}: {angle} = {worst:.6g} rad is beyond {MAX_ANGLE:g} rad, where float64 no longer "
                "resolves the angle; wrap it into [-pi, pi) first (pendulum.wrap_angle)"
            )


def _plant_x0(x0, plant: Plant) -> np.ndarray:
    """Another plant's initial state: ``plant.state_names`` in order, finite, its angles within MAX_ANGLE."""
    state = plant.check_state(x0, "x0")
    check_angles(state, "x0", plant)
    return state


def _x0(x0) -> np.ndarray:
    try:
        state = np.array(x0, dtype=float)  # a contiguous copy, safe to hand to CasADi buffers
    except (TypeError, ValueError):
        state = None
    if state is not None and state.shape == (_N,):  # the common case, checked in floats
        values = state.tolist()
        if all(map(math.isfinite, values)) and abs(values[_ITHETA]) <= MAX_ANGLE:
            return state
    array = finite_array("x0", x0, f"of shape ({_N},)")  # the checks again, for their messages
    if array.shape != (_N,):
        raise InputError(f"x0 must have shape ({_N},) ordered [{', '.join(STATE_NAMES)}], got shape {array.shape}")
    check_angles(array)
    raise AssertionError("unreachable: x0 passed every check after failing one")  # pragma: no cover


def output_times(t_final: float, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """``n_points`` evenly spaced times over [0, t_final] (``np.linspace`` to the bit), read-only, and the output
    times after 0 as the methods get them (``Runs.t_out``: the same memory, which no method writes; writable, so
    that the driver reads its address three times faster).  Remembered for the grids of up to 100,001 points last
    used (a 2001-point grid costs ~5 us, a tenth of a run's Python)."""
    times = _cached_times(t_final, n_points) if n_points <= _CACHED_GRID_POINTS else _times(t_final, n_points)
    t = times.view()
    t.flags.writeable = False
    return t, times[1:]


@lru_cache(maxsize=16)  # bounded: 16 grids of at most 0.8 MB
def _cached_times(t_final: float, n_points: int) -> np.ndarray:
    return _times(t_final, n_points)


def _times(t_final: float, n_points: int) -> np.ndarray:
    t = np.arange(n_points, dtype=float)  # np.linspace(0, t_final, n_points) to the bit, without its overhead
    t *= t_final / (n_points - 1)
    t[-1] = t_final
    return t


def _n_points(n_points) -> int:
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2:
        raise InputError(f"n_points must be an integer >= 2, got {n_points!r}")
    check_output_size(1, int(n_points))
    return int(n_points)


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
    """The output times and states before ``t_event``, then the event itself as the last sample if its state is
    finite (else the outputs before it, at least the first)."""
    keep = int(np.searchsorted(t, t_event, side="left"))
    state_event = np.asarray(state_event, dtype=float)
    if not np.isfinite(state_event).all():
        keep = max(keep, 1)
        return t[:keep], states[:keep]
    return np.append(t[:keep], t_event), np.concatenate([states[:keep], state_event[None, :]])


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
            rows = states[a:b].reshape(-1, states.shape[-1])
            (v,) = evaluate_function(force, rows, np.repeat(gains[a:b], n, axis=0), np.repeat(plants[a:b], n, axis=0))
            u[a:b] = v.reshape(b - a, n)
    return u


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
    max_steps: int | None = None,
    u_max: float | None = None,
    x_max: float | None = None,
    tolerance: Tolerance = Tolerance(),
    sample_time: float | None = None,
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
    method : str, optional
        A name of :data:`pendulum.simulation.METHODS` (``pendulum.simulation.METHODS[name]`` describes
        it).  None (the default): :func:`pendulum.simulation.default_method`, ``"auto"`` where a C
        compiler is found, else ``"cvodes"``; the same default as :func:`pendulum.simulate_batch`,
        the studies and the command line.  The method used is ``Trajectory.method``.

        - ``"auto"``: DOP853 while the run is not stiff, SciPy's variable-order BDF (exact Jacobian)
          where it is, as DOP853's own stages detect it; until it first switches it takes exactly
          DOP853's steps.
        - ``"dop853"``, ``"dopri5"``: the explicit Dormand-Prince pairs 8(5,3) and 5(4), dense output.
        - ``"bdf"``: SciPy's variable-order BDF alone, step for step.
        - ``"cvodes"``: SUNDIALS CVODES (BDF, Newton on the exact Jacobian); needs no compiler.
        - ``"rk4"``, ``"rk4-numpy"``: classical fixed-step Runge-Kutta with step ``dt``.
    rtol, atol : float, optional
        Relative and absolute tolerances of the adaptive methods (> 0; default 5e-8 each,
        :data:`pendulum.simulation.DEFAULT_RTOL`), with
        SciPy's meaning (``rtol`` at least 2.2e-14).  Not for RK4.
    n_points : int
        Number of output times, evenly spaced over [0, t_final] (>= 2).  The metrics of an
        adaptive run do not depend on it (see :meth:`Trajectory.metrics`).
    dt : float, optional
        RK4 step, s (> 0; default 1e-3; the step used is ``dt`` or slightly less, see
        :func:`pendulum.simulation.rk4_grid`).  Only for RK4.
    max_steps : int, optional
        Step limit (default 100000): over the whole run for the compiled adaptive methods (accepted
        and rejected steps), between two output times for CVODES.  Not for RK4.
    u_max : float, optional
        Force limit, N (> 0): the controller's force is clipped to ``[-u_max, u_max]`` in the composed
        closed loop, so the saturated law is what is simulated (``Trajectory.u`` is the clipped force).
        A NaN or infinite force passes through unclipped (and the run is "non-finite").
    x_max : float, optional
        Half-length of the track, centred at x = 0, m (> 0; None or ``math.inf``: no track).  A run whose
        cart first reaches ``|x| > x_max`` ends there, status ``"off-track"``, its last state on the edge
        (see ``pendulum.simulation.METHODS[name].events`` for how each method locates the crossing).
    tolerance : Tolerance
        The thresholds of the run's status: ``"converged"`` within them at ``t_final``; a run beyond
        ``tolerance.runaway`` stops there, ``"diverged"``.
    sample_time : float, optional
        A digital controller's period, s (> 0): the controller is sampled at ``t = k sample_time`` and its
        input held until the next sample (zero-order hold), as on a lab rig.  Any controller can be run
        so; a controller with a ``sample(t, state)`` method (trajectory LQR, MPC) is asked through it.
        The plant is integrated by CVODES between the samples and output times (``method`` None or
        ``"cvodes"``; ``rtol``, ``atol``, ``max_steps`` as for CVODES).  ``Trajectory.u`` is the held input,
        ``info["samples"]`` the number of samples and ``info["controller_s"]`` the controller's compute
        time at each.  None (the default): continuous feedback.

    Returns
    -------
    Trajectory
        Times, states (theta not wrapped), control force, ``status`` and ``message``.  A run that
        stopped early (diverged, non-finite, off-track, failed) ends where it stopped; nothing is raised
        for how a run ended.

    Raises
    ------
    InputError
        (A ValueError; :class:`~pendulum.errors.InputTypeError` for a wrong type.)  If ``x0`` is not 4
        finite numbers, ``t_final``, ``dt``, ``rtol`` or ``atol`` is not positive, ``n_points < 2``, the
        method is unknown, an option is given that the method ignores, ``x_max`` is not positive or is
        below ``|x0[0]|``, or the run exceeds a size limit (:data:`pendulum.simulation.MAX_OUTPUT_VALUES`,
        :data:`pendulum.simulation.MAX_RK4_STEPS`).
    CompilerError
        For a compiled method asked for by name, if no C compiler is found or it fails.  With the default
        method (None), a compile that fails warns (RuntimeWarning, saying why) and the run uses ``"cvodes"``.

    Warns
    -----
    AccuracyWarning
        When ``rtol`` or ``atol`` is above :data:`pendulum.simulation.MAX_TOLERANCE` (1e-2), or, with RK4,
        when the step is beyond the stability limit of a mode of the closed loop near the run.  The run is
        still made; its status is then ``"inaccurate"`` where it would be converged or unsettled, and
        ``Trajectory.warnings`` holds the messages.

    Examples
    --------
    Case 1 of the paper: from hanging down, swing up and balance at x = 0.

    >>> import numpy as np
    >>> traj = simulate([0.01, np.pi, 0, 0], 20.0, rtol=1e-10, atol=1e-10)
    >>> traj.states.shape, traj.method, traj.status
    ((2001, 4), 'auto', 'converged')

    The same run with CVODES, which needs no compiler:

    >>> slow = simulate([0.01, np.pi, 0, 0], 20.0, method="cvodes", rtol=1e-10, atol=1e-10)
    >>> bool(np.abs(slow.states - traj.states).max() < 1e-4)
    True

    On a track of half-length 0.5 m the swing-up of case 1 takes the cart off it:

    >>> short = simulate([0.01, np.pi, 0, 0], 20.0, x_max=0.5)
    >>> short.status, round(float(short.t[-1]), 4), round(float(short.x[-1]), 9)
    ('off-track', 0.2574, 0.5)
    """
    chosen = default_method() if method is None else method_named(method)
    if is_sampled_only(controller):  # trajectory LQR, MPC: asked at the samples, no law to compose
        if sample_time is None:
            raise InputError(
                f"controller {controller.name!r} is sampled (it has sample(t, state), not a CasADi law): "
                f"give sample_time=, the period at which it is asked, e.g. sample_time=0.02"
            )
    else:
        controller = check_controller(controller)
    owner = check_plants_match(controller, params)
    terms = _terms(owner)
    roles = terms.get("roles")
    if not isinstance(tolerance, Tolerance):
        raise InputTypeError(f"tolerance must be a pendulum.Tolerance, got {type(tolerance).__name__}")
    state0 = _x0(x0) if roles is None else _plant_x0(x0, owner)
    t_final = positive("simulate", "t_final", t_final)
    n_points = _n_points(n_points)
    u_max = check_force_limit(u_max)
    x_max = check_track_limit(x_max)
    if x_max is not None and abs(state0[track := owner.roles.track]) > x_max:
        what = "the cart starts off the track, |x|" if roles is None else f"|{owner.track}|"
        raise InputError(f"x0: {what} = {abs(state0[track]):g} > x_max = {x_max:g}")
    if sample_time is not None:
        return _simulate_sampled(
            state0, t_final, params, controller, owner, method, rtol, atol, max_steps, dt, n_points, u_max, x_max,
            tolerance, sample_time,
        )  # fmt: skip
    settings = chosen.settings("simulate", rtol=rtol, atol=atol, max_steps=max_steps, dt=dt)
    loop = closed_loop_of(controller, u_max=u_max)
    gains, plant = np.asarray(controller.vector(), dtype=float), params.vector()
    t, t_out = output_times(t_final, n_points)
    states = np.empty((n_points, state0.size))
    states[0] = state0
    x_ref = float(controller.x_ref)
    runs = Runs(
        loop=loop, x0=state0[None], gains=gains[None], plants=plant[None], x_ref=np.array([x_ref]), t_out=t_out,
        batch=1, runaway=tolerance.runaway, x_max=math.inf if x_max is None else x_max, single=True,
    )  # fmt: skip
    chosen, settings, outcome, inaccurate, problems = drive(
        chosen, runs, settings, states[1:][None], defaulted=method is None, owner="simulate"
    )
    code, t_reached, final = str(outcome.code[0]), float(outcome.t_reached[0]), outcome.final[0]
    status = status_of(code, final, x_ref, tolerance, roles)
    if inaccurate[0] and status in ("converged", "unsettled"):
        status = "inaccurate"
    info = {key: int(value[0]) for key, value in outcome.stats.items()}
    if chosen.adaptive and not chosen.implicit:
        info.pop("njevals", None)  # (always 0)
    if not chosen.adaptive:
        info = {"h": outcome.h, "steps": info["nsteps"]}
    info["t_reached"] = t_reached
    if problems:
        info["warnings"] = problems
    if code != "ok":  # stopped early: the outputs before the stop, then the stop
        t, states = _until_event(t, states, t_reached, final)
        t.flags.writeable = False
    info["stop"], info["t_final"] = code, t_final
    if settings.max_steps is not None:
        info["max_steps"] = settings.max_steps
    if outcome.detail is not None and outcome.detail[0] is not None:
        info["detail"] = outcome.detail[0]
    diagnosis = _diagnosis(chosen, code, outcome, runs, final, t_reached, roles=roles)
    if diagnosis is not None:
        info["diagnosis"] = diagnosis
    detail = None if outcome.detail is None else outcome.detail[0]
    message = lambda: status_message(  # noqa: E731  (when read)
        status, code, t_reached=t_reached, t_final=t_final, final=final, x_ref=x_ref, tolerance=tolerance,
        method=chosen.name, max_steps=settings.max_steps, x_max=x_max, diagnosis=diagnosis, detail=detail, **terms,
    )  # fmt: skip
    # The force is evaluated when read, from the states: they are read-only, so that it cannot disagree with them.
    states.flags.writeable = False
    if chosen.needs_compiler:  # by the compiled library
        compiler = _adaptive._compiler_for(chosen.name)
        u = lambda: _adaptive._force(loop, compiler, states, gains, plant)  # noqa: E731
    else:
        u = lambda: force_along(loop.force, states[None], gains[None], plant[None])[0]  # noqa: E731
    samples = (lambda: chosen.samples(runs, settings, 0)) if chosen.grid_free_metrics else None
    return Trajectory(
        t=t, states=states, u=u, params=params, controller=controller, method=chosen.name, info=info,
        u_max=u_max, status=status, x_max=x_max, message=message, tolerance=tolerance, samples=samples,
    )  # fmt: skip


def _simulate_sampled(
    state0, t_final, params, controller, owner, method, rtol, atol, max_steps, dt, n_points, u_max, x_max, tolerance,
    sample_time,
) -> Trajectory:  # fmt: skip
    """A sampled-data run (:mod:`pendulum.simulation._sampled`), as a :class:`Trajectory`."""
    from pendulum.simulation._sampled import check_sample_time, run_sampled

    if method not in (None, "cvodes"):
        raise InputError(
            f"sample_time runs with method='cvodes' (the held input restarts the integrator at every sample), "
            f"not {method!r}"
        )
    if dt is not None:
        raise InputError("dt is RK4's step; a sampled-data run is integrated by CVODES (set rtol/atol)")
    sample_time = check_sample_time(sample_time, t_final)
    chosen = method_named("cvodes")
    settings = chosen.settings("simulate", rtol=rtol, atol=atol, max_steps=max_steps, dt=None)
    if is_sampled_only(controller):
        force, gains = None, np.zeros(0)
    else:
        force, gains = closed_loop_of(controller, u_max=u_max).force, np.asarray(controller.vector(), dtype=float)
    plant = params.vector()
    t, _ = output_times(t_final, n_points)
    x_ref = float(controller.x_ref)
    terms = _terms(owner)
    run = run_sampled(
        plant=owner, controller=controller, force=force, gains=gains, params=plant, x0=state0, t=t,
        sample_time=sample_time, u_max=u_max, x_max=x_max, x_ref=x_ref, runaway=tolerance.runaway,
        rtol=settings.rtol, atol=settings.atol, max_steps=settings.max_steps,
    )  # fmt: skip
    status = status_of(run.code, run.final, x_ref, tolerance, terms.get("roles"))
    states, u = run.states, run.u
    if run.code != "ok":
        keep = int(np.searchsorted(t, run.t_reached, side="left"))
        t, states = _until_event(t, states, run.t_reached, run.final)
        u = np.append(u[:keep], u[keep - 1] if keep else math.nan)[: t.size]
        t.flags.writeable = False
    states.flags.writeable = False
    info = {
        "sample_time": sample_time, "samples": run.samples, "controller_s": run.controller_s,
        "t_reached": run.t_reached, "stop": run.code, "t_final": t_final, "max_steps": settings.max_steps,
    }  # fmt: skip
    if run.detail is not None:
        info["detail"] = run.detail
    message = status_message(
        status, run.code, t_reached=run.t_reached, t_final=t_final, final=run.final, x_ref=x_ref,
        tolerance=tolerance, method="cvodes", max_steps=settings.max_steps, x_max=x_max, detail=run.detail, **terms,
    )  # fmt: skip
    return Trajectory(
        t=t, states=states, u=u, params=params, controller=controller, method="cvodes", info=info, u_max=u_max,
        status=status, x_max=x_max, message=message, tolerance=tolerance, samples=None,
    )  # fmt: skip


def _diagnosis(
    method: Method, code: str, outcome, runs: Runs, final: np.ndarray, t_reached: float, i: int = 0,
    roles: Roles | None = None,
):  # fmt: skip
    """Why run ``i`` used up its steps (see :func:`pendulum.simulation._status.diagnose`), from the closed loop's
    Jacobian where it stopped; None for any other stop."""
    if code != "max_steps":
        return None
    final = np.asarray(final, dtype=float)
    with np.errstate(all="ignore"):
        (jacobian,) = evaluate_function(runs.loop.jacobian, final[None], runs.row("gains", i), runs.row("plants", i))
    steps = float(outcome.stats["nsteps"][i]) if "nsteps" in outcome.stats else math.nan
    n = final.size
    explicit = not method.implicit
    return diagnose(np.asarray(jacobian).reshape(n, n), final, t_reached / max(steps, 1.0), explicit, roles)


def _message(
    method: Method, status: str, code: str, outcome, runs: Runs, settings, tolerance: Tolerance,
    x_max: float | None, final: np.ndarray, t_reached: float, i: int = 0, option: str = "",
    roles: Roles | None = None, track: tuple[str, str] = ("x", "m"),
) -> str:  # fmt: skip
    """The message of run ``i`` of a batch (:func:`pendulum.simulation._status.status_message`)."""
    return status_message(
        status, code, t_reached=t_reached, t_final=runs.t_final, final=final, x_ref=float(runs.row("x_ref", i)),
        tolerance=tolerance, method=method.name, max_steps=settings.max_steps, x_max=x_max,
        diagnosis=_diagnosis(method, code, outcome, runs, final, t_reached, i, roles=roles),
        detail=None if outcome.detail is None else outcome.detail[i], option=option, roles=roles, track=track,
    )  # fmt: skip
