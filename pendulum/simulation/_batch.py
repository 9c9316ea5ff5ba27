"""Many runs at once: :func:`simulate_batch` and :class:`BatchResult`.

The runs are integrated by fixed-step RK4 in compiled C (see
:mod:`pendulum.simulation._compiled`) on the composed closed loop of any
controller, mapped over the batch on all cores with CasADi's
``map(..., "thread")``, or by the adaptive DOPRI5/DOP853 driver of
:mod:`pendulum.simulation._adaptive` (each run its own steps, the runs spread
over the cores by OpenMP); there is no Python loop over runs.  Initial states,
gains and plant parameters can each be shared or given per run.  On a track
``|x| <= x_max`` every method stops a run where its cart first leaves it
(status "off-track").
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

from pendulum._validate import named_rows, real_number
from pendulum.model import (
    PARAM_NAMES,
    STATE_NAMES,
    Controller,
    Params,
    Unified,
    check_controller,
    check_params,
    closed_loop_of,
    evaluate_function,
    gain_rows,
    plant_rows,
    x_refs,
)
from pendulum.simulation import _compiled as compiled
from pendulum.simulation._adaptive import ADAPTIVE_METHODS, AdaptiveRuns, _compiler_for, integrate_adaptive
from pendulum.simulation._cache import CompilerError, find_compiler
from pendulum.simulation._limits import (
    AccuracyWarning,
    check_max_steps,
    check_output_size,
    rk4_unstable,
    tolerance_problems,
)
from pendulum.simulation._metrics import Metrics, metric_arrays, metrics_at
from pendulum.simulation._single import (
    Trajectory,
    _until_event,
    check_angles,
    check_force_limit,
    check_track_limit,
    force_along,
    rk4_grid,
    wrap_angle,
)

__all__ = ["BATCH_METHODS", "STATUSES", "BatchResult", "Tolerance", "simulate_batch"]

#: Integration back ends of :func:`simulate_batch`: fixed-step RK4 (compiled C, numpy) and the adaptive pairs.
BATCH_METHODS = ("compiled", "numpy", *ADAPTIVE_METHODS)

# Output states (of 4 numbers) per threaded call of the compiled map; see simulate_batch.
_MAX_OUTPUTS_PER_CALL = 250_000

#: Possible values of :attr:`BatchResult.status`.
STATUSES = ("converged", "unsettled", "diverged", "non-finite", "failed", "off-track", "inaccurate")

# BatchResult.status of an adaptive run that stopped early, by its pendulum.simulation._adaptive.RUN_STATUSES.
_STOPPED = {
    "non-finite": "non-finite",
    "runaway": "diverged",
    "max_steps": "failed",
    "step_too_small": "failed",
    "off-track": "off-track",
}

_N = len(STATE_NAMES)


@dataclass(frozen=True)
class Tolerance:
    """Thresholds that classify the final state of a run (see :attr:`BatchResult.status`).

    Parameters
    ----------
    x : float
        ``|x - x_ref|`` at most this for "converged", m.
    theta : float
        ``|wrap(theta)|`` at most this for "converged", rad.
    xdot, thetadot : float
        ``|xdot|`` (m/s) and ``|thetadot|`` (rad/s) at most these for "converged".
    runaway : float
        ``|x - x_ref|`` (m) or ``|xdot|`` (m/s) above this is "diverged".

    Examples
    --------
    >>> Tolerance().x
    0.5
    """

    x: float = 0.5
    theta: float = 0.05
    xdot: float = 0.5
    thetadot: float = 0.5
    runaway: float = 100.0

    def __post_init__(self) -> None:
        for name in ("x", "theta", "xdot", "thetadot", "runaway"):
            value = real_number("Tolerance", name, getattr(self, name))
            if value <= 0:
                raise ValueError(f"Tolerance.{name} must be positive, got {value!r}")
            object.__setattr__(self, name, value)


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class BatchResult:
    """The outcome of :func:`simulate_batch`.

    Attributes
    ----------
    final : numpy.ndarray, shape (B, 4)
        State at ``t_final`` of every run (theta not wrapped); NaN/inf for non-finite runs,
        NaN for adaptive runs stopped before ``t_final`` (``info["t_reached"]``);
        for a run that left the track, its state at the event, on the edge.
    status : numpy.ndarray of str, shape (B,)
        Per run, from the final state with the :class:`Tolerance` used:
        ``"non-finite"`` (the state overflowed to inf/NaN),
        ``"diverged"`` (finite, but ``|x - x_ref|`` or ``|xdot|`` above ``runaway``),
        ``"converged"`` (within the tolerances of the upright equilibrium at ``x_ref``),
        ``"unsettled"`` (anything else: still moving at ``t_final``),
        ``"failed"`` (adaptive methods only: the integrator gave up before
        ``t_final``, after ``max_steps`` steps or with a step below the
        resolution of t),
        ``"off-track"`` (the cart left the track ``|x| <= x_max``, whatever
        its state then),
        ``"inaccurate"`` (the run would be "converged" or "unsettled", but was
        made at settings that cannot give a meaningful result: ``rtol`` or
        ``atol`` above :data:`pendulum.simulation.MAX_TOLERANCE`, or an RK4
        step beyond the stability limit of the closed loop near the run; see
        ``info["warnings"]``).  The adaptive methods stop a run as soon as its
        state is non-finite or beyond ``runaway`` ("non-finite", "diverged").
    x0, gains, params : numpy.ndarray, shapes (B, 4), (B, k), (B, 6)
        The inputs of every run, broadcast (gains ordered as
        ``controller.gain_names``, params ``[M, m, l, g, beta, J]``).
    controller : Controller
        The controller whose law was simulated (its gains are the defaults of ``gains``).
    t_final, dt : float
        End time and the RK4 step actually used, s (``dt`` is NaN for the adaptive methods).
    method : str
        ``"compiled"``, ``"numpy"``, ``"dopri5"``, ``"dop853"`` or ``"auto"``.
    t : numpy.ndarray, shape (N,) or None
        Output times when trajectories were requested.
    states : numpy.ndarray, shape (B, N, 4) or None
        Trajectories when requested.
    info : dict
        Adaptive methods: ``rtol``, ``atol``, and per run (B,) arrays
        ``nsteps`` (accepted steps), ``netfails`` (rejected steps),
        ``nfevals`` (evaluations of the right-hand side) and ``t_reached``
        (where the run stopped, ``t_final`` unless it stopped early).  Empty for RK4
        unless ``x_max`` was given.  With ``x_max``, every method adds
        ``t_off_track`` (B,), the time each run left the track (NaN if it did
        not), and the RK4 methods ``t_reached`` (B,) (``t_final`` or that time).
        Trajectories are NaN after a run left the track.  Every method adds
        ``warnings`` (a list of messages) when it warned with
        :class:`~pendulum.simulation.AccuracyWarning`.
    u_max : float or None
        The force limit the runs were simulated under, N (None: none).
    x_max : float or None
        The track's half-length the runs were simulated on, m (None: no track).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate_batch
    >>> result = simulate_batch([[0.0, 0.3, 0, 0], [0.01, -2.414, 0, 0]], 10.0, n_points=101)
    >>> result.counts()
    {'converged': 1, 'unsettled': 0, 'diverged': 0, 'non-finite': 1, 'failed': 0, 'off-track': 0, 'inaccurate': 0}
    >>> result.states.shape, result.converged.tolist()
    ((2, 101, 4), [True, False])
    """

    final: np.ndarray
    status: np.ndarray
    x0: np.ndarray
    gains: np.ndarray
    params: np.ndarray
    controller: Controller
    t_final: float
    dt: float
    method: str
    t: np.ndarray | None = None
    states: np.ndarray | None = None
    info: dict = field(default_factory=dict)
    u_max: float | None = None
    x_max: float | None = None

    def __len__(self) -> int:
        return self.final.shape[0]

    @property
    def converged(self) -> np.ndarray:
        """Boolean mask (B,) of the runs whose status is "converged"."""
        return self.status == "converged"

    @property
    def x_ref(self) -> np.ndarray:
        """Commanded cart position of every run (B,), m."""
        return x_refs(self.controller, self.gains)

    def __repr__(self) -> str:
        # Short: the batch in one line with its status counts, not its arrays
        counts = ", ".join(f"{status}: {n}" for status, n in self.counts().items() if n)
        points = "" if self.t is None else f", n_points={self.t.size}"
        return (
            f"BatchResult(method={self.method!r}, runs={len(self)}, t_final={self.t_final:g} s{points}, "
            f"status={{{counts}}}, controller={type(self.controller).__name__})"
        )

    def counts(self) -> dict[str, int]:
        """Number of runs of each status, in the order of :data:`STATUSES` (example: :class:`BatchResult`)."""
        return {name: int(np.count_nonzero(self.status == name)) for name in STATUSES}

    @cached_property  # (evaluated once: metrics() reads it too)
    def u(self) -> np.ndarray:
        """Control force (B, N) along the saved trajectories, N (evaluated on first access, then kept)."""
        states = self._require_states()
        force = closed_loop_of(self.controller, u_max=self.u_max).force
        with np.errstate(all="ignore"):
            return force_along(force, states, self.gains, self.params)

    def _require_states(self) -> np.ndarray:
        if self.states is None:
            raise ValueError("trajectories were not saved: call simulate_batch(..., n_points=N) to keep them")
        return self.states

    def metrics(self, threshold: float = np.pi / 180) -> dict[str, np.ndarray]:
        """Metrics of every run (definitions in :mod:`pendulum.simulation._metrics`), one (B,) array per name.

        Needs the trajectories (``n_points`` given to :func:`simulate_batch`);
        computed on that output grid.  Non-finite runs give NaN (or -1 for
        the integer metrics) where their states are not finite.

        Parameters
        ----------
        threshold : float
            Smallest swing counted by ``oscillations``, rad (default 1 degree).

        Returns
        -------
        dict of str to numpy.ndarray
            Keys :data:`pendulum.simulation.METRIC_NAMES`.

        Raises
        ------
        ValueError
            If the trajectories were not saved.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> result = simulate_batch([[0.01, 3.14159, 0, 0], [0.0, 0.5, 0, 0]], 5.0, n_points=501)
        >>> result.metrics()["swing_up_time"].round(2).tolist()
        [1.24, 0.0]
        """
        states = self._require_states()
        with np.errstate(invalid="ignore", over="ignore"):
            return metric_arrays(self.t, states, self.u, self.x_ref, threshold=threshold)

    def metrics_of(self, i: int) -> Metrics:
        """The :class:`~pendulum.simulation.Metrics` of run ``i`` (see :meth:`metrics`).

        Parameters
        ----------
        i : int
            Index of the run.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> simulate_batch([0.0, 0.5, 0, 0], 5.0, n_points=51).metrics_of(0).turns
        0
        """
        return metrics_at(self.metrics(), i)

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`~pendulum.simulation.Trajectory` (needs saved trajectories).

        A run that left the track ends at the event, as :func:`pendulum.simulate` ends it.

        Parameters
        ----------
        i : int
            Index of the run.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> traj = simulate_batch([0.0, 0.5, 0, 0], 2.0, n_points=21).trajectory(0)
        >>> traj.states.shape, traj.method
        ((21, 4), 'rk4 (compiled)')
        """
        states, t, u = self._require_states()[i], self.t, self.u[i]
        off_track = self.status[i] == "off-track"
        if off_track:
            t, states = _until_event(self.t, states, float(self.info["t_off_track"][i]), self.final[i])
            u = np.append(u[: t.size - 1], self._force_at(self.final[i : i + 1], i))
        params = Params(**dict(zip(PARAM_NAMES, self.params[i].tolist(), strict=True)))
        return Trajectory(
            t=t,
            states=states,
            u=u,
            params=params,
            controller=self.controller.with_gains(self.gains[i]),
            method=self.method if self.method in ADAPTIVE_METHODS else f"rk4 ({self.method})",
            info={"h": self.dt} if self.method not in ADAPTIVE_METHODS else _run_info(self.info, i),
            u_max=self.u_max,
            status="off-track" if off_track else "inaccurate" if self.status[i] == "inaccurate" else "ok",
            x_max=self.x_max,
        )

    def _force_at(self, states: np.ndarray, i: int) -> np.ndarray:
        """The control force of run ``i`` at states (n, 4), N."""
        force = closed_loop_of(self.controller, u_max=self.u_max).force
        (u,) = evaluate_function(force, states, self.gains[i], self.params[i])
        return np.ravel(u)


def _batch_size(**arrays: np.ndarray) -> int:
    sizes = {name: a.shape[0] for name, a in arrays.items() if a.shape[0] != 1}
    if len(set(sizes.values())) > 1:
        raise ValueError("batch sizes differ: " + ", ".join(f"{k} has {v} rows" for k, v in sizes.items()))
    return next(iter(sizes.values()), 1)


def available_threads() -> int:
    """The CPUs this process may run on (the default thread count of :func:`simulate_batch`).

    Examples
    --------
    >>> available_threads() >= 1
    True
    """
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@lru_cache(maxsize=64)
def _mapped(function: ca.Function, batch: int, threads: int) -> ca.Function:
    return function.map(batch, "thread", threads) if threads > 1 else function.map(batch, "serial")


def _classify(final: np.ndarray, x_ref: np.ndarray, tol: Tolerance) -> np.ndarray:
    finite = np.isfinite(final).all(axis=1)
    with np.errstate(invalid="ignore"):
        ex = np.abs(final[:, 0] - x_ref)
        runaway = (ex > tol.runaway) | (np.abs(final[:, 2]) > tol.runaway)
        near = (
            (ex <= tol.x)
            & (np.abs(wrap_angle(final[:, 1])) <= tol.theta)
            & (np.abs(final[:, 2]) <= tol.xdot)
            & (np.abs(final[:, 3]) <= tol.thetadot)
        )
    status = np.full(final.shape[0], "unsettled", dtype="<U10")
    status[near] = "converged"
    status[runaway] = "diverged"
    status[~finite] = "non-finite"
    return status


def _run_info(info: dict, i: int) -> dict:
    """The solver statistics of run ``i`` of an adaptive batch, as :attr:`Trajectory.info` holds them."""
    return {key: info[key][i].item() for key in ("nsteps", "nfevals", "netfails", "t_reached")}


def _only_for(method: str, **given) -> None:
    """Reject options that the chosen method would silently ignore."""
    ignored = [name for name, value in given.items() if value is not None]
    if ignored:
        adaptive = method in ADAPTIVE_METHODS
        which = (
            "the RK4 methods 'compiled' and 'numpy'"
            if adaptive
            else "the adaptive methods 'dopri5', 'dop853' and 'auto'"
        )
        raise ValueError(
            f"{', '.join(ignored)} {'applies' if len(ignored) == 1 else 'apply'} to {which} only; "
            f"method='{method}' would ignore {'it' if len(ignored) == 1 else 'them'}"
        )


def _positive_integer(name: str, value, allow_none: bool = True) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer{' or None' if allow_none else ''}, got {value!r}")
    return int(value)


def simulate_batch(
    x0,
    t_final: float,
    *,
    dt: float | None = None,
    params: Params = Params(),
    controller: Controller = Unified(),
    gains=None,
    plants=None,
    n_points: int | None = None,
    method: str = "compiled",
    threads: int | None = None,
    tolerance: Tolerance = Tolerance(),
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int | None = None,
    u_max: float | None = None,
    x_max: float | None = None,
) -> BatchResult:
    """Simulate many runs of the closed loop at once, with fixed-step RK4 (default) or DOPRI5/DOP853 in compiled C.

    Parameters
    ----------
    x0 : array_like, shape (B, 4) or (4,)
        Initial states ``[x, theta, xdot, thetadot]``; one row shared by all
        runs if 1-D.
    t_final : float
        End time, s (> 0).
    dt : float, optional
        RK4 step, s (> 0; default 1e-3); the step used is ``dt`` or slightly
        less (see :func:`pendulum.simulation.rk4_grid`).  Only for the RK4
        methods ``"compiled"`` and ``"numpy"``.
    params : Params
        The plant shared by all runs (unless ``plants`` is given).
    controller : Controller
        The law, and the gains shared by all runs (unless ``gains`` is given);
        default law (9) with the paper's gains.
    gains : array_like, shape (B, j) or (j,), optional
        Per-run gains: the first j of ``controller.gain_names`` (for law (9),
        ``[k1, k2, k3, k4, c, x_ref]``, or ``[k1, k2, k3, k4]``), the rest from
        ``controller`` (see :func:`pendulum.model.gain_rows`).
    plants : array_like, shape (B, 6), optional
        Per-run plant parameters ``[M, m, l, g, beta, J]``.
    n_points : int, optional
        Keep the trajectories on ``n_points`` evenly spaced times over
        [0, t_final] (memory: B * n_points * 32 bytes); default: final states only.
    method : {"compiled", "numpy", "dopri5", "dop853", "auto"}
        ``"compiled"`` (default) uses CasADi-generated C compiled with the
        system C compiler, cached on disk; if no compiler is found, or it
        fails, it warns once per call and uses ``"numpy"``, the
        numpy-vectorised RK4.  ``"dopri5"``, ``"dop853"`` and ``"auto"`` (DOP853
        switching to BDF where a run is stiff) are the adaptive methods of
        :func:`pendulum.simulation.integrate_adaptive` in compiled C
        (each run its own steps, error control ``rtol``/``atol``); they stop
        a run as soon as it is non-finite or beyond ``tolerance.runaway``, and
        raise :class:`~pendulum.simulation.CompilerError` where no compiler is found.
    threads : int, optional
        Threads of the compiled map or of the adaptive driver (default: the
        CPUs available to the process).  The results do not depend on it.
    tolerance : Tolerance
        Thresholds of the per-run status.
    rtol, atol : float, optional
        Tolerances of the adaptive methods, with SciPy's meaning (> 0;
        default 1e-8 each; ``rtol`` at least 2.2e-14).  Only for the adaptive
        methods.
    max_steps : int, optional
        Most steps of one adaptive run, accepted and rejected (default
        100000); a run that needs more is "failed".  Only for the adaptive
        methods.
    u_max : float, optional
        Force limit, N (> 0), applied in the composed closed loop of every
        run (see :func:`pendulum.simulate`).
    x_max : float, optional
        Half-length of the track, centred at x = 0, m (> 0; None or
        ``math.inf``: no track).  A run whose cart first reaches ``|x| >
        x_max`` stops there with status "off-track"; its ``final`` state is
        the state on the edge and ``info["t_off_track"]`` the time.
        ``"dopri5"``/``"dop853"``/``"auto"`` locate the event in the step by dense
        output (:func:`pendulum.simulation.integrate_adaptive`); the RK4
        methods check after each step and locate the crossing within it by
        cubic Hermite interpolation (:func:`pendulum.simulation.track_events`).
        A run that starts off the track is "off-track" at t = 0.

    Warns
    -----
    AccuracyWarning
        When ``rtol`` or ``atol`` is above :data:`pendulum.simulation.MAX_TOLERANCE`,
        or an RK4 step is beyond the stability limit of the closed loop near
        some runs (see :func:`pendulum.simulate`); those runs are "inaccurate"
        where they would be "converged" or "unsettled".

    Returns
    -------
    BatchResult
        Final states, per-run status, and trajectories if requested.  A run
        that diverges is marked in ``status``; it never makes the batch fail.

    Raises
    ------
    TypeError
        If ``params``, ``controller`` or ``tolerance`` has the wrong type.
    ValueError
        On bad shapes, non-finite inputs, ``t_final <= 0``, ``dt <= 0``,
        ``n_points < 2``, an unknown method, ``threads < 1``, mismatched batch
        sizes, ``plants`` given together with a non-default ``params``, an
        option the method would ignore, a bad tolerance, ``max_steps`` or
        ``x_max``, or a size beyond a limit of :mod:`pendulum.simulation`.
    CompilerError
        With ``"dopri5"``/``"dop853"``/``"auto"``, if no C compiler is found or it fails.

    Examples
    --------
    >>> import numpy as np
    >>> x0 = np.zeros((3, 4)); x0[:, 0] = 0.01; x0[:, 1] = [np.pi, 0.5, -0.5]
    >>> result = simulate_batch(x0, 10.0)
    >>> result.final.shape, result.status.tolist()
    ((3, 4), ['converged', 'converged', 'converged'])
    >>> sweep = simulate_batch([0.01, np.pi, 0, 0], 5.0, gains=[[2, 140, 6, 60], [2, 100, 6, 60]])
    >>> len(sweep)
    2

    The adaptive DOPRI5 stops the run that runs away (theta0 = -2.414) as soon as it does:

    >>> x0 = [[0.01, np.pi, 0, 0], [0.01, -2.414, 0, 0]]
    >>> adaptive = simulate_batch(x0, 10.0, method="dopri5", rtol=1e-8, atol=1e-8)
    >>> adaptive.status.tolist(), bool(adaptive.info["t_reached"][1] < 10.0)
    (['converged', 'diverged'], True)

    On a track of half-length 0.5 m, case 1 (hanging, x0 = 1 cm) leaves it; a run near upright stays on it:

    >>> track = simulate_batch([[0.01, np.pi, 0, 0], [0.0, 0.05, 0, 0]], 10.0, x_max=0.5)
    >>> track.status.tolist(), track.info["t_off_track"].round(4).tolist()
    (['off-track', 'converged'], [0.2574, nan])
    """
    if method not in BATCH_METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(BATCH_METHODS)}")
    params, controller = check_params(params), check_controller(controller)
    if not isinstance(tolerance, Tolerance):
        raise TypeError(f"tolerance must be a pendulum.Tolerance, got {type(tolerance).__name__}")
    states0 = named_rows("x0", x0, STATE_NAMES)
    check_angles(states0)
    t_final = real_number("simulate_batch", "t_final", t_final)
    if t_final <= 0:
        raise ValueError(f"t_final must be positive, got {t_final!r}")
    adaptive = method in ADAPTIVE_METHODS
    if adaptive:
        _only_for(method, dt=dt)
    else:
        _only_for(method, rtol=rtol, atol=atol, max_steps=max_steps)
        dt = 1e-3 if dt is None else real_number("simulate_batch", "dt", dt)
        if dt <= 0:
            raise ValueError(f"dt must be positive, got {dt!r}")
    if n_points is not None and (
        isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2
    ):
        raise ValueError(f"n_points must be an integer >= 2 or None, got {n_points!r}")
    threads = _positive_integer("threads", threads)
    max_steps = None if max_steps is None else check_max_steps(max_steps, "simulate_batch")
    if plants is not None and params != Params():
        raise ValueError("give the plant either as params= (shared) or as plants= (per run), not both")
    rows, _ = gain_rows(controller, gains)
    param_rows = params.vector()[None, :] if plants is None else plant_rows(plants)
    batch = _batch_size(x0=states0, gains=rows, plants=param_rows)
    n_out = 1 if n_points is None else int(n_points) - 1
    check_output_size(batch, n_out + 1)
    u_max = check_force_limit(u_max, "simulate_batch")
    x_max = check_track_limit(x_max, "simulate_batch")
    loop = closed_loop_of(controller, u_max=u_max)

    stopped, info, h = None, {}, math.nan
    # The trajectories go straight into the result, states[:, 1:] (row 0 is x0): no second copy.
    states = None if n_points is None else np.empty((batch, n_out + 1, _N))
    if states is not None:
        states[:, 0] = states0
    traj = np.empty((batch, 1, _N)) if states is None else states[:, 1:]
    events = None  # RK4 with x_max: the (B, 6) event records of the tracked integrators
    problems: list[str] = []  # settings at which (some) results cannot be trusted
    inaccurate = np.zeros(batch, dtype=bool)  # the runs they concern
    if adaptive:
        problems = tolerance_problems(1e-8 if rtol is None else rtol, 1e-8 if atol is None else atol)
        inaccurate[:] = bool(problems)
    else:
        steps, h = rk4_grid(t_final, n_out + 1, dt)
        inaccurate, problem = _rk4_unstable_runs(loop, states0, rows, param_rows, x_refs(controller, rows), h, batch)
        problems = [] if problem is None else [problem]
    for problem in problems:  # before the runs, which may fail because of them
        warnings.warn(problem, AccuracyWarning, stacklevel=2)
    if adaptive:
        runs = _adaptive_into(
            traj, loop, states0, rows, param_rows, x_refs(controller, rows),
            np.linspace(0.0, t_final, n_out + 1)[1:],
            compiler=_compiler_for(method), method=method,
            rtol=1e-8 if rtol is None else rtol, atol=1e-8 if atol is None else atol,
            max_steps=100_000 if max_steps is None else max_steps,
            runaway=tolerance.runaway, threads=threads or available_threads(),
            x_max=math.inf if x_max is None else x_max,
        )  # fmt: skip
        stopped = runs.status
        info = {
            "rtol": 1e-8 if rtol is None else float(rtol),
            "atol": 1e-8 if atol is None else float(atol),
            "nsteps": runs.accepted,
            "netfails": runs.rejected,
            "nfevals": runs.evaluations,
            "t_reached": runs.t_reached,
        }
        if x_max is not None:
            info["t_off_track"] = np.where(runs.status == "off-track", runs.t_reached, np.nan)
    if method == "compiled":
        compiler = find_compiler()
        if compiler is None:
            warnings.warn(
                "pendulum: no C compiler (gcc or cc) found; simulate_batch uses the slower numpy RK4",
                RuntimeWarning,
                stacklevel=2,
            )
            method = "numpy"
        else:
            try:
                events = _run_compiled(
                    loop, compiler, steps, n_out, h, batch, states0, rows, param_rows, threads, x_max, out=traj
                )
            except CompilerError as error:
                warnings.warn(
                    f"pendulum: {error}; simulate_batch uses the slower numpy RK4", RuntimeWarning, stacklevel=2
                )
                method = "numpy"
    if method == "numpy":
        x0_columns = np.broadcast_to(states0.T, (_N, batch))
        if x_max is None:
            compiled.rk4_numpy(loop, x0_columns, rows.T, param_rows.T, h, steps, n_out, out=traj)
        else:
            _, events = compiled._rk4_numpy_tracked(
                loop, x0_columns, rows.T, param_rows.T, h, steps, n_out, x_max, out=traj
            )

    final = traj[:, -1, :].copy()
    off_track = np.zeros(batch, dtype=bool)
    if events is not None:  # RK4 on a track: where each run left it, and NaN after that
        t_off, event_states = compiled.track_events(loop, events, final, rows, param_rows, h, x_max)
        off_track = ~np.isnan(t_off)
        final[off_track] = event_states[off_track]
        traj[np.linspace(0.0, t_final, n_out + 1)[None, 1:] > t_off[:, None]] = np.nan
        info = {"t_reached": np.where(off_track, t_off, t_final), "t_off_track": t_off}
    elif stopped is not None and x_max is not None:
        off_track = stopped == "off-track"
        final[off_track] = runs.final[off_track]
    x0_all = np.broadcast_to(states0, (batch, _N)).copy()
    gains_all = np.broadcast_to(rows, (batch, rows.shape[1])).copy()
    status = _classify(final, x_refs(controller, gains_all), tolerance)
    if stopped is not None:
        for code, name in _STOPPED.items():
            status[stopped == code] = name
    status[off_track] = "off-track"
    status[inaccurate & ((status == "converged") | (status == "unsettled"))] = "inaccurate"
    if problems:
        info["warnings"] = problems
    t = None if n_points is None else np.linspace(0.0, t_final, int(n_points))
    return BatchResult(
        final=final,
        status=status,
        x0=x0_all,
        gains=gains_all,
        params=np.broadcast_to(param_rows, (batch, param_rows.shape[1])).copy(),
        controller=controller,
        t_final=t_final,
        dt=h,
        method=method,
        t=t,
        states=states,
        info=info,
        u_max=u_max,
        x_max=x_max,
    )


def _rk4_unstable_runs(
    loop, states0: np.ndarray, rows: np.ndarray, param_rows: np.ndarray, x_ref: np.ndarray, h: float, batch: int
) -> tuple[np.ndarray, str | None]:
    """The runs (B,) whose RK4 step ``h`` is beyond the stability limit of the closed loop near them, and the
    message (None if no run is concerned); see :func:`pendulum.simulation.rk4_unstable`.

    The closed-loop Jacobian is evaluated at every run's initial state and at the upright and hanging
    states at its x_ref (once per distinct input: a shared plant and gains give two points for the
    equilibria)."""
    n_start = 1 if max(states0.shape[0], rows.shape[0], param_rows.shape[0]) == 1 else batch
    n_eq = 1 if max(rows.shape[0], param_rows.shape[0]) == 1 else batch
    upright = np.zeros((n_eq, _N))
    upright[:, 0] = np.broadcast_to(x_ref, (n_eq,))
    hanging = upright.copy()
    hanging[:, 1] = math.pi
    points = np.concatenate([np.broadcast_to(states0, (n_start, _N)), upright, hanging])
    sizes = (n_start, n_eq, n_eq)
    per_point = [np.concatenate([np.broadcast_to(r, (n, r.shape[1])) for n in sizes]) for r in (rows, param_rows)]
    with np.errstate(all="ignore"):
        (jacobians,) = evaluate_function(loop.jacobian, points, *per_point)
        bad, largest, fastest = rk4_unstable(jacobians.reshape(-1, _N, _N), h)
    start, up, down = np.split(bad, [n_start, n_start + n_eq])
    bad = np.broadcast_to(start, (batch,)) | np.broadcast_to(up | down, (batch,))
    if not bad.any():
        return bad, None
    return bad, (
        f"RK4 step h = {h:.3g} s is beyond the stability limit {largest:.3g} s of the fastest mode near "
        f"{np.count_nonzero(bad)} of {batch} run(s) (|lambda| up to {fastest:.3g} 1/s); their results may be "
        'meaningless (status "inaccurate"): use a smaller dt'
    )


def _run_compiled(
    loop,
    compiler: str,
    steps: int,
    n_out: int,
    h: float,
    batch: int,
    states0: np.ndarray,
    rows: np.ndarray,
    param_rows: np.ndarray,
    threads: int | None,
    x_max: float | None = None,
    *,
    out: np.ndarray,
) -> np.ndarray | None:
    """The compiled map over the batch, in chunks of runs, into ``out`` (B, n_out, 4) (a view is fine); with x_max
    the (B, 6) event records, else None."""
    # one plant for all runs: compile it in as constants (faster); per-run plants stay inputs
    shared_plant = param_rows[0] if param_rows.shape[0] == 1 else None
    track = x_max is not None
    function = compiled.rk4_compiled(loop, steps, n_out, compiler, shared_plant, track=track)
    # Evaluate through CasADi buffers on numpy memory: a column-major (k, B) CasADi matrix is a
    # row-major (B, k) array, and the (4, B * n_out) output is the row-major (B, n_out, 4) trajectory.
    inputs = [
        np.ascontiguousarray(np.broadcast_to(r, (batch, r.shape[1])), dtype=float) for r in (states0, rows, param_rows)
    ]
    steps_h = np.full(batch, h)  # every input of a mapped Function has one column per run
    scalars = [steps_h, np.full(batch, x_max)] if track else [steps_h]
    events = np.empty((batch, compiled._NE)) if track else None
    # CasADi builds the (dense) sparsity of a mapped output explicitly, which costs seconds for
    # tens of millions of entries; so long trajectories are mapped in chunks of runs (a loop over
    # chunks, each chunk one threaded call).
    chunk = batch if batch * n_out <= _MAX_OUTPUTS_PER_CALL else max(1, _MAX_OUTPUTS_PER_CALL // n_out)
    contiguous = out.flags.c_contiguous
    piece = None if contiguous else np.empty((min(chunk, batch), n_out, _N))  # then copied into `out`
    for start in range(0, batch, chunk):
        stop = min(batch, start + chunk)
        buffer, run = _mapped(function, stop - start, threads or available_threads()).buffer()
        for k, array in enumerate([*inputs, *scalars]):
            buffer.set_arg(k, memoryview(array[start:stop]))
        target = out[start:stop] if contiguous else piece[: stop - start]
        buffer.set_res(0, memoryview(target))
        if track:
            buffer.set_res(1, memoryview(events[start:stop]))
        run()
        if not contiguous:
            out[start:stop] = target
    return events


# Output states per call of the adaptive driver when the trajectories are kept (64 MB of float64): a batch
# is integrated in calls over this many outputs' worth of runs, each copied into the result.
_MAX_ADAPTIVE_OUTPUTS = 2_000_000


def _adaptive_into(
    out: np.ndarray, loop, states0: np.ndarray, rows: np.ndarray, param_rows: np.ndarray, refs: np.ndarray,
    t_out: np.ndarray, **options,
) -> AdaptiveRuns:  # fmt: skip
    """:func:`integrate_adaptive` of the batch into ``out`` (B, n_out, 4), in calls over chunks of runs (a run's
    result does not depend on the other runs of its call); the statistics of all runs."""
    batch, n_out = out.shape[:2]
    if out.flags.c_contiguous or batch * n_out <= _MAX_ADAPTIVE_OUTPUTS:
        runs = integrate_adaptive(loop, states0, rows, param_rows, t_out, x_ref=refs, **options)
        out[:] = runs.states
        return runs
    per_call = max(1, _MAX_ADAPTIVE_OUTPUTS // n_out)
    fields = ("status", "t_reached", "final", "accepted", "rejected", "evaluations", "jacobians")
    parts = []  # the statistics of each call (not its states: they are copied, then freed)
    for a in range(0, batch, per_call):
        b = min(batch, a + per_call)
        part = [r if r.shape[0] == 1 else r[a:b] for r in (states0, rows, param_rows, refs)]
        runs = integrate_adaptive(loop, *part[:3], t_out, x_ref=part[3], **options)
        out[a:b] = runs.states
        parts.append({name: getattr(runs, name) for name in fields})
        del runs
    return AdaptiveRuns(states=out, **{name: np.concatenate([part[name] for part in parts]) for name in fields})
