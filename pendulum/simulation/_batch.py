"""Many runs at once: :func:`simulate_batch` and :class:`BatchResult`.

The runs go through the same driver and methods as :func:`pendulum.simulate`
(:data:`pendulum.simulation.METHODS`, default :func:`~pendulum.simulation.default_method`): the
compiled adaptive methods integrate every run with its own steps, spread over the cores by OpenMP;
RK4 maps a compiled step over the runs.  There is no Python loop over runs except for CVODES, the
fallback where no compiler is found.  Initial states, gains and plant parameters can each be shared
or given per run.  Every run ends with one of :data:`pendulum.simulation.STATUSES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from pendulum._validate import named_rows
from pendulum.errors import InputError, InputTypeError
from pendulum.model import (
    Controller,
    Params,
    Plant,
    Unified,
    check_controller,
    check_plants_match,
    closed_loop_of,
    controller_plant,
    evaluate_function,
    gain_rows,
    plant_rows,
    x_refs,
)
from pendulum.simulation._driver import drive
from pendulum.simulation._limits import check_max_steps, check_output_size
from pendulum.simulation._methods import Runs, default_method, method_named
from pendulum.simulation._methods._base import positive
from pendulum.simulation._methods.rk4 import available_threads
from pendulum.simulation._metrics import METRIC_NAMES, Metrics, metric_arrays, metrics_at
from pendulum.simulation._single import (
    Trajectory,
    _message,
    _roles,
    _terms,
    _until_event,
    check_angles,
    check_force_limit,
    check_track_limit,
    force_along,
    step_metrics,
)
from pendulum.simulation._status import STATUSES, Tolerance, statuses

__all__ = ["STATUSES", "BatchResult", "Tolerance", "simulate_batch"]


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class BatchResult:
    """The outcome of :func:`simulate_batch`.

    Attributes
    ----------
    final : numpy.ndarray, shape (B, 4)
        The state of every run where it stopped (theta not wrapped): at ``t_final``, or at
        ``info["t_reached"]`` for a run that stopped early (diverged: at the runaway bound; off-track: on
        the edge; non-finite: the last finite state, where the compiled methods stopped, or the last finite
        output of CVODES and RK4; failed: where the integrator gave up).
    status : numpy.ndarray of str, shape (B,)
        How each run ended, one of :data:`pendulum.simulation.STATUSES` (the same vocabulary as
        :attr:`pendulum.simulation.Trajectory.status`); :meth:`message` says it for one run.
    x0, gains, params : numpy.ndarray, shapes (B, 4), (B, k), (B, 6)
        The inputs of every run, broadcast (gains ordered as
        ``controller.gain_names``, params ``[M, m, l, g, beta, J]``).
    controller : Controller
        The controller whose law was simulated (its gains are the defaults of ``gains``).
    t_final, dt : float
        End time and the RK4 step actually used, s (``dt`` is NaN for the adaptive methods).
    method : str
        The name of the method used (a key of :data:`pendulum.simulation.METHODS`).
    t : numpy.ndarray, shape (N,) or None
        Output times when trajectories were requested.
    states : numpy.ndarray, shape (B, N, 4) or None
        Trajectories when requested.
    info : dict
        Per run (B,) arrays: ``t_reached`` (where the run stopped, ``t_final`` unless it stopped early),
        ``stop`` (how its integration ended: ``"ok"``, or the stop code of
        :mod:`pendulum.simulation._status`); adaptive methods add ``rtol``, ``atol``, ``max_steps`` and per
        run ``nsteps`` (accepted steps), ``netfails`` (rejected steps), ``nfevals`` (evaluations of the
        right-hand side), and for ``"bdf"``/``"auto"`` ``njevals`` (Jacobians).  With ``x_max``, ``t_off_track``
        (B,), the time each run left the track (NaN if it did not).  Trajectories are NaN after a run
        stopped.  ``warnings`` (a list of messages) when the call warned with
        :class:`~pendulum.simulation.AccuracyWarning`.
    u_max : float or None
        The force limit the runs were simulated under, N (None: none).
    x_max : float or None
        The track's half-length the runs were simulated on, m (None: no track).
    tolerance : Tolerance
        The thresholds that classified the runs.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate_batch
    >>> result = simulate_batch([[0.0, 0.3, 0, 0], [0.01, -2.414, 0, 0]], 10.0, n_points=101)
    >>> result.counts()
    {'converged': 1, 'unsettled': 0, 'diverged': 1, 'non-finite': 0, 'off-track': 0, 'failed': 0, 'inaccurate': 0}
    >>> result.states.shape, result.converged.tolist()
    ((2, 101, 4), [True, False])
    >>> result.message(1).split(" at t = ")[0]
    'diverged: |xdot| = 100 m/s beyond the runaway bound 100'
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
    tolerance: Tolerance = Tolerance()

    @property
    def plant(self) -> Plant:
        """The plant of the runs (the controller's)."""
        return controller_plant(self.controller)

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
            raise InputError("trajectories were not saved: call simulate_batch(..., n_points=N) to keep them")
        return self.states

    def metrics(self, threshold: float = np.pi / 180, *, basis: str | None = None) -> dict[str, np.ndarray]:
        """Metrics of every run (definitions in :mod:`pendulum.simulation._metrics`), one (B,) array per name.

        Parameters
        ----------
        threshold : float
            Smallest swing counted by ``oscillations``, rad (default 1 degree).
        basis : {None, "steps", "grid"}
            ``"steps"``: from each run's accepted steps and dense output, as
            :meth:`pendulum.simulation.Trajectory.metrics` (each run is integrated again, alone, with its
            trace on: the same steps, one run after the other; about the time of the batch on one
            thread), so they do not depend on ``n_points`` and need no saved trajectories; only for
            the compiled adaptive methods.  ``"grid"``: on the saved output grid (needs ``n_points``);
            non-finite runs give NaN (or -1 for the integer metrics) where their states are not finite.
            None (default): ``"steps"`` where the method has them, else ``"grid"``.

        Returns
        -------
        dict of str to numpy.ndarray
            Keys :data:`pendulum.simulation.METRIC_NAMES`.

        Raises
        ------
        InputError
            If ``basis="grid"`` and the trajectories were not saved, or ``basis="steps"`` with a method
            that has no dense output of its steps.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> result = simulate_batch([[0.01, 3.14159, 0, 0], [0.0, 0.5, 0, 0]], 5.0)
        >>> result.metrics()["swing_up_time"].round(2).tolist()
        [1.24, 0.0]
        """
        method = method_named(self.method)
        if basis is None:
            basis = "steps" if method.grid_free_metrics else "grid"
        if basis not in ("steps", "grid"):
            raise InputError(f"basis must be 'steps' or 'grid', got {basis!r}")
        if basis == "steps":
            if not method.grid_free_metrics:
                raise InputError(
                    f"basis='steps': method {self.method!r} has no dense output of its steps; use basis='grid'"
                )
            runs, settings = self._runs(), self._settings()  # (once: rebuilding them per run cost as much again)
            per_run = [self._step_metrics(method, runs, settings, i, threshold) for i in range(len(self))]
            return {name: np.array([getattr(m, name) for m in per_run]) for name in METRIC_NAMES}
        states = self._require_states()
        with np.errstate(invalid="ignore", over="ignore"):
            return metric_arrays(self.t, states, self.u, self.x_ref, threshold=threshold, roles=_roles(self.plant))

    def metrics_of(self, i: int, threshold: float = np.pi / 180) -> Metrics:
        """The :class:`~pendulum.simulation.Metrics` of run ``i``, from its steps where the method has them
        (see :meth:`metrics`), else from the output grid.

        Parameters
        ----------
        i : int
            Index of the run.
        threshold : float
            Smallest swing counted by ``oscillations``, rad.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> simulate_batch([0.0, 0.5, 0, 0], 5.0, n_points=51).metrics_of(0).turns
        0
        """
        method = method_named(self.method)
        if not method.grid_free_metrics:
            return metrics_at(self.metrics(threshold, basis="grid"), i)
        return self._step_metrics(method, self._runs(), self._settings(), i, threshold)

    def _step_metrics(self, method, runs: Runs, settings, i: int, threshold: float) -> Metrics:
        """Run ``i``'s metrics from its steps (:func:`pendulum.simulation._single.step_metrics`)."""
        t, states = method.samples(runs, settings, i)
        return step_metrics(
            runs.loop, t, states, self.gains[i], self.params[i], float(self.x_ref[i]), threshold=threshold
        )

    def message(self, i: int) -> str:
        """One sentence on how run ``i`` ended, with the remedy that fits (as ``Trajectory.message``)."""
        method = method_named(self.method)
        runs, settings = self._runs(), self._settings()
        code = str(self.info["stop"][i])
        outcome = _RunOutcome(self.info, i)
        x_max = self.x_max
        return _message(
            method, str(self.status[i]), code, outcome, runs, settings, self.tolerance, x_max, self.final[i],
            float(self.info["t_reached"][i]), i, **_terms(self.plant),
        )  # fmt: skip

    def _runs(self) -> Runs:
        """The runs of this batch again (for their samples and messages)."""
        t_out = np.linspace(0.0, self.t_final, 2 if self.t is None else self.t.size)[1:]
        return Runs(
            loop=closed_loop_of(self.controller, u_max=self.u_max), x0=self.x0, gains=self.gains, plants=self.params,
            x_ref=np.ascontiguousarray(self.x_ref, dtype=float), t_out=t_out, batch=len(self),
            runaway=self.tolerance.runaway, x_max=math.inf if self.x_max is None else self.x_max,
        )  # fmt: skip

    def _settings(self):
        method = method_named(self.method)
        if method.adaptive:
            return method.settings("BatchResult", rtol=self.info["rtol"], atol=self.info["atol"],
                                   max_steps=self.info["max_steps"])  # fmt: skip
        return method.settings("BatchResult", dt=self.dt)

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`~pendulum.simulation.Trajectory` (needs saved trajectories).

        A run that stopped early ends where it stopped, as :func:`pendulum.simulate` ends it.

        Parameters
        ----------
        i : int
            Index of the run.

        Examples
        --------
        >>> from pendulum import simulate_batch
        >>> traj = simulate_batch([0.0, 0.5, 0, 0], 2.0, n_points=21).trajectory(0)
        >>> traj.states.shape, traj.method, traj.status
        ((21, 4), 'auto', 'unsettled')
        """
        states, t, u = self._require_states()[i], self.t, self.u[i]
        stopped = str(self.info["stop"][i]) != "ok"
        if stopped:
            final = self.final[i]
            t, states = _until_event(self.t, states, float(self.info["t_reached"][i]), final)
            appended = np.isfinite(final).all()  # the stop itself is the last sample, with its force
            u = np.append(u[: t.size - 1], self._force_at(final[None], i)) if appended else u[: t.size]
        names = [p.name for p in self.plant.parameters]
        params = self.plant.Params(**dict(zip(names, self.params[i].tolist(), strict=True)))
        method = method_named(self.method)
        info = {"t_reached": float(self.info["t_reached"][i])}
        if method.adaptive:
            counts = ("nsteps", "nfevals", "netfails", "njevals")
            info.update({key: self.info[key][i].item() for key in counts if key in self.info})
        else:
            info["h"] = self.dt
        runs, settings = (self._runs(), self._settings()) if method.grid_free_metrics else (None, None)
        return Trajectory(
            t=t,
            states=states,
            u=u,
            params=params,
            controller=self.controller.with_gains(self.gains[i]),
            method=self.method,
            info=info,
            u_max=self.u_max,
            status=str(self.status[i]),
            x_max=self.x_max,
            message=self.message(i),
            tolerance=self.tolerance,
            samples=(lambda: method.samples(runs, settings, i)) if runs is not None else None,
        )

    def _force_at(self, states: np.ndarray, i: int) -> np.ndarray:
        """The control force of run ``i`` at states (n, 4), N."""
        force = closed_loop_of(self.controller, u_max=self.u_max).force
        (u,) = evaluate_function(force, states, self.gains[i], self.params[i])
        return np.ravel(u)


class _RunOutcome:
    """The parts of an :class:`~pendulum.simulation._methods.Outcome` that a message of run ``i`` reads, from
    a BatchResult's info."""

    def __init__(self, info: dict, i: int) -> None:
        self.stats = {key: info[key] for key in ("nsteps",) if key in info}
        self.detail = info.get("detail")


def _batch_size(**arrays: np.ndarray) -> int:
    sizes = {name: a.shape[0] for name, a in arrays.items() if a.shape[0] != 1}
    if len(set(sizes.values())) > 1:
        raise InputError("batch sizes differ: " + ", ".join(f"{k} has {v} rows" for k, v in sizes.items()))
    return next(iter(sizes.values()), 1)


def _positive_integer(name: str, value, allow_none: bool = True) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name} must be a positive integer{' or None' if allow_none else ''}, got {value!r}")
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
    method: str | None = None,
    threads: int | None = None,
    tolerance: Tolerance = Tolerance(),
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int | None = None,
    u_max: float | None = None,
    x_max: float | None = None,
) -> BatchResult:
    """Simulate many runs of the closed loop at once, by the same methods as :func:`pendulum.simulate`, in compiled C.

    Parameters
    ----------
    x0 : array_like, shape (B, 4) or (4,)
        Initial states ``[x, theta, xdot, thetadot]``; one row shared by all
        runs if 1-D.
    t_final : float
        End time, s (> 0).
    dt : float, optional
        RK4 step, s (> 0; default 1e-3); the step used is ``dt`` or slightly
        less (see :func:`pendulum.simulation.rk4_grid`).  Only for ``"rk4"``
        and ``"rk4-numpy"``.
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
    method : str, optional
        A name of :data:`pendulum.simulation.METHODS`.  None (the default):
        :func:`pendulum.simulation.default_method`, the same default as
        :func:`pendulum.simulate`: ``"auto"`` where a C compiler is found
        (every run its own steps, spread over the cores), else ``"cvodes"``
        (run after run), with a warning.  The compiled adaptive methods stop a
        run as soon as it is non-finite, beyond ``tolerance.runaway`` or off the
        track.  ``"rk4"`` maps CasADi-generated C of fixed-step RK4 over the
        runs (``"rk4-numpy"``, numpy, where it cannot be compiled).  A method
        asked for by name that needs a compiler raises
        :class:`~pendulum.simulation.CompilerError` where none works.
    threads : int, optional
        Threads of the compiled map or of the adaptive driver (default: the
        CPUs available to the process).  The results do not depend on it.
    tolerance : Tolerance
        Thresholds of the per-run status.
    rtol, atol : float, optional
        Tolerances of the adaptive methods, with SciPy's meaning (> 0;
        default 5e-8 each, as :func:`pendulum.simulate`; ``rtol`` at least 2.2e-14).  Only for the adaptive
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

    The default method stops the run that runs away (theta0 = -2.414) as soon as it does:

    >>> x0 = [[0.01, np.pi, 0, 0], [0.01, -2.414, 0, 0]]
    >>> adaptive = simulate_batch(x0, 10.0)
    >>> adaptive.status.tolist(), bool(adaptive.info["t_reached"][1] < 10.0)
    (['converged', 'diverged'], True)

    On a track of half-length 0.5 m, case 1 (hanging, x0 = 1 cm) leaves it; a run near upright stays on it:

    >>> track = simulate_batch([[0.01, np.pi, 0, 0], [0.0, 0.05, 0, 0]], 10.0, x_max=0.5)
    >>> track.status.tolist(), track.info["t_off_track"].round(4).tolist()
    (['off-track', 'converged'], [0.2574, nan])
    """
    chosen = default_method() if method is None else method_named(method)
    controller = check_controller(controller)
    owner = check_plants_match(controller, params)
    if not isinstance(tolerance, Tolerance):
        raise InputTypeError(f"tolerance must be a pendulum.Tolerance, got {type(tolerance).__name__}")
    states0 = named_rows("x0", x0, owner.state_names)
    check_angles(states0, plant=None if owner.name == "cartpole" else owner)
    t_final = positive("simulate_batch", "t_final", t_final)
    if n_points is not None and (
        isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 2
    ):
        raise InputError(f"n_points must be an integer >= 2 or None, got {n_points!r}")
    threads = _positive_integer("threads", threads)
    if max_steps is not None:
        max_steps = check_max_steps(max_steps, "simulate_batch")
    settings = chosen.settings("simulate_batch", rtol=rtol, atol=atol, max_steps=max_steps, dt=dt)
    if plants is not None and params != owner.Params():
        raise InputError("give the plant either as params= (shared) or as plants= (per run), not both")
    rows, _ = gain_rows(controller, gains)
    per_run = plant_rows if owner.name == "cartpole" else owner.param_rows
    param_rows = params.vector()[None, :] if plants is None else per_run(plants)
    batch = _batch_size(x0=states0, gains=rows, plants=param_rows)
    n_out = 1 if n_points is None else int(n_points) - 1
    check_output_size(batch, n_out + 1)
    u_max = check_force_limit(u_max, "simulate_batch")
    x_max = check_track_limit(x_max, "simulate_batch")
    loop = closed_loop_of(controller, u_max=u_max)
    refs = np.ascontiguousarray(x_refs(controller, rows), dtype=float)
    t = np.linspace(0.0, t_final, n_out + 1)
    runs = Runs(
        loop=loop, x0=np.ascontiguousarray(states0), gains=np.ascontiguousarray(rows, dtype=float),
        plants=np.ascontiguousarray(param_rows, dtype=float), x_ref=refs, t_out=t[1:], batch=batch,
        runaway=tolerance.runaway, x_max=math.inf if x_max is None else x_max, threads=threads or available_threads(),
    )  # fmt: skip
    # The trajectories go straight into the result, states[:, 1:] (row 0 is x0): no second copy.
    n = owner.n_states
    states = None if n_points is None else np.empty((batch, n_out + 1, n))
    if states is not None:
        states[:, 0] = states0
    out = np.empty((batch, 1, n)) if states is None else states[:, 1:]
    chosen, settings, outcome, inaccurate, problems = drive(
        chosen, runs, settings, out, defaulted=method is None, owner="simulate_batch"
    )
    outcome = outcome.as_arrays()
    status = statuses(outcome.code, outcome.final, refs if refs.size == batch else np.broadcast_to(refs, (batch,)),
                      tolerance, _roles(owner))  # fmt: skip
    status[inaccurate & ((status == "converged") | (status == "unsettled"))] = "inaccurate"
    info: dict = {key: value for key, value in outcome.stats.items() if chosen.adaptive}
    if chosen.adaptive:
        info.update(rtol=settings.rtol, atol=settings.atol, max_steps=settings.max_steps)
        if not chosen.implicit:
            info.pop("njevals", None)
    info["t_reached"] = outcome.t_reached
    info["stop"] = outcome.code
    if outcome.detail is not None:
        info["detail"] = outcome.detail
    if x_max is not None:
        info["t_off_track"] = np.where(outcome.code == "off-track", outcome.t_reached, np.nan)
    if problems:
        info["warnings"] = problems
    return BatchResult(
        final=outcome.final,
        status=status,
        x0=np.broadcast_to(states0, (batch, n)).copy(),
        gains=np.broadcast_to(rows, (batch, rows.shape[1])).copy(),
        params=np.broadcast_to(param_rows, (batch, param_rows.shape[1])).copy(),
        controller=controller,
        t_final=t_final,
        dt=outcome.h,
        method=chosen.name,
        t=None if n_points is None else t,
        states=states,
        info=info,
        u_max=u_max,
        x_max=x_max,
        tolerance=tolerance,
    )
