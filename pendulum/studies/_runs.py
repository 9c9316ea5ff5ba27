"""The machinery every study shares: settings, chunked runs on any executor, per-run metrics, the Dataset.

A study is a list of *runs* (initial state, plant, force limit, track limit).
They are split into chunks of at most ``chunk_size`` runs that share a force
and a track limit; each chunk goes to :func:`run_chunk`, a top-level (hence
picklable) function that simulates it with :func:`pendulum.simulate_batch`
(an adaptive method, ``RunSettings.method``; stopped early on runaway), computes the per-run variables of
:data:`RUN_VARIABLES` on a coarse output grid and drops the trajectories.  The
chunks run in this process, or on any :class:`concurrent.futures.Executor`
(``dask.distributed.Client(...).get_executor()`` included); they are gathered
in submission order, and each run is integrated with its own steps, so the
result does not depend on the executor or the chunking.

Every run is of the plant of ``RunSettings.params`` (:func:`pendulum.model.plant_of`: the cart-pole, or
another plant's ``pendulum.plant(name).Params()``), and is measured through the plant's roles
(:attr:`pendulum.model.Plant.roles`): below, ``x`` is its track coordinate (the cart; the Furuta arm's
angle, rad), ``theta`` its pendulum angle from upright (with several, each: the metrics of
:mod:`pendulum.simulation._metrics` combine them) and ``u`` its input (a force in N, a torque in N m).
Names and defaults that follow from the plant are in :mod:`pendulum.studies._plants`.

Per-run variables (``RUN_VARIABLES``; units of the cart-pole, another plant's in :func:`run_units`):

``status``
    :data:`pendulum.STATUSES` of :func:`pendulum.simulate_batch`, with
    ``"off-track"`` wherever ``max |x| > x_max`` (on the output grid, or as
    the simulator reports it where it takes ``x_max``), and ``"non-finite"``
    wherever the law's force is not finite at a reached state.
``success``
    ``status == "converged"``: at ``t_final`` within the :class:`~pendulum.Tolerance`
    of the upright equilibrium at ``x_ref``, and never off the track.
``swing_up_time``
    The first output time after which ``|wrap(theta)| < pi/2`` for the rest
    of the run (:mod:`pendulum.simulation._metrics`), s; NaN for runs stopped
    before ``t_final`` and for runs that end outside the upper half plane.
``settling_time``
    The later of the 2 % settling times of ``x - x_ref`` and ``wrap(theta)``, s,
    for successful runs; NaN otherwise.
``peak_force``, ``peak_x``
    ``max |u|`` (N, the saturated force) and ``max |x|`` (m) over the output
    samples that were reached (a run stopped early: up to its stop);
    ``peak_force`` is NaN where the law's force was NaN there.
``final_error``
    ``max(|x - x_ref|, |wrap(theta)|, |xdot|, |thetadot|)`` at ``t_final``
    (mixed units, max norm: the distance from upright at ``x_ref``); NaN for
    runs stopped before ``t_final``.
``t_stop``
    Where the integration stopped, s (``t_final`` unless it ran away).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, CancelledError, Executor, wait
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from pendulum._validate import limit
from pendulum.errors import InputError, InputTypeError, PendulumError
from pendulum.model import (
    FUNCTION_NAMES,
    PARAM_NAMES,
    Controller,
    Params,
    Plant,
    Unified,
    casadi_function,
    check_controller,
    controller_plant,
    evaluate_function,
    function_key,
    numpy_expressions,
    plant_of,
)
from pendulum.simulation import (
    MAX_OUTPUT_VALUES,
    STATUSES,
    Tolerance,
    metric_arrays,
    simulate_batch,
)
from pendulum.studies._plants import (
    CARTPOLE_COORDINATE_ATTRS,
    coordinate_attrs,
    is_cartpole,
    run_units,
    state_coords,
)

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "MAX_STUDY_RUNS",
    "RUN_VARIABLES",
    "ClusterError",
    "RunSettings",
    "check_settings",
    "default_chunk_timeout",
    "run_chunk",
    "wilson_interval",
]

#: Local tolerances of the adaptive method every study uses by default (see :class:`RunSettings`).
DEFAULT_RTOL = 1e-7
DEFAULT_ATOL = 1e-8

#: Most runs of one study (a 2000 x 2000 grid): the Dataset stays below ~250 MB.
MAX_STUDY_RUNS = 4_000_000

#: Per-run variables of every study Dataset, and their units on the cart-pole (definitions in this module's
#: docstring; another plant's units: :func:`pendulum.studies._plants.run_units`).
RUN_VARIABLES = {
    "status": "",
    "success": "",
    "swing_up_time": "s",
    "settling_time": "s",
    "peak_force": "N",
    "peak_x": "m",
    "final_error": "mixed (m, rad, m/s, rad/s), max norm",
    "t_stop": "s",
}

#: Fixed width of the status strings (so that they round-trip through netCDF and zarr unchanged).
STATUS_DTYPE = "<U10"


@dataclass(frozen=True, kw_only=True)
class RunSettings:
    """How every run of a study is simulated and judged: one object that every study takes as ``settings``.

    A study's own arguments say *which* runs it makes (the plane and grid, the box and samples, the
    varied parameters, the force limits); its execution arguments (``executor``, ``chunk_timeout``,
    ``progress``) say *where* they run and how the caller waits for them.  Everything else is here:
    what each run integrates and how it is judged (recorded in the Dataset's attrs), and how many
    runs go into one call of :func:`pendulum.simulate_batch` (``chunk_size``, bounded together
    with ``t_final`` and ``output_dt`` by the memory of one chunk).  A RunSettings is picklable and
    travels with each chunk to a worker.

    Every field is keyword-only and checked when the object is built, with an
    :class:`~pendulum.errors.InputError` naming the field; :meth:`replace` derives another.

    Parameters
    ----------
    t_final : float
        Horizon, s.
    params : Params
        The plant (the nominal plant of a robustness study, which varies it): :class:`pendulum.Params`
        (the cart-pole, the default) or another plant's, ``pendulum.plant(name).Params()``.
    controller : Controller
        The law and its (fixed) gains, written for the plant of ``params`` (a controller's ``plant``;
        :class:`pendulum.Unified`, the default, is the cart-pole's law (9)).
    tolerance : Tolerance
        Thresholds of the final status.
    method : str or None
        The adaptive method of :func:`pendulum.simulate_batch`, one of
        the methods with error control (``rtol``, ``atol``) of
        :data:`pendulum.simulation.METHODS`; None (default): the package's
        default method.
    rtol, atol : float
        Local tolerances of the adaptive method.  The defaults 1e-7 / 1e-8 keep
        the state error far below the :class:`~pendulum.Tolerance` thresholds
        (0.05 rad, 0.5 m) over 30 s while taking ~1300 steps per run; near a
        basin boundary no tolerance decides the outcome robustly, and the tests
        exclude such cells.
    output_dt : float
        Spacing of the output grid on which the metrics are computed, s.
    u_max, x_max : float or None
        Force limit (N) and track half-length (m); None or inf: none.  On another
        plant, the limits of its input (in its unit: N m for the Furuta arm's torque)
        and of its track coordinate (rad for the Furuta arm).  A study that sweeps
        them (:func:`~pendulum.studies.limits`) takes them as its own arguments instead.
    chunk_size : int
        Most runs per chunk (one call of :func:`pendulum.simulate_batch`, and one
        executor task); the result does not depend on it.

    Raises
    ------
    InputError
        For a value out of range, naming the field (``RunSettings.t_final must be ...``);
        an :class:`~pendulum.errors.InputTypeError` for a value of the wrong type, or for a
        controller written for another plant than ``params`` (the message names both).

    Examples
    --------
    >>> settings = RunSettings(t_final=10.0)
    >>> settings.n_points, settings.method is None
    (501, True)
    >>> settings.replace(u_max=50.0).u_max
    50.0
    >>> import pendulum
    >>> furuta = pendulum.plant("furuta").Params()
    >>> RunSettings(params=furuta, controller=pendulum.FurutaUnified()).plant.name
    'furuta'
    >>> RunSettings(params=furuta)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pendulum.errors.InputTypeError: RunSettings.controller 'unified' is written for the 'cartpole' plant, but ...
    >>> RunSettings(t_final=-1.0)
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: RunSettings.t_final must be a positive finite number of s, got -1.0
    """

    t_final: float = 30.0
    params: Params = Params()
    controller: Controller = Unified()
    tolerance: Tolerance = Tolerance()
    method: str | None = None
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    output_dt: float = 0.02
    u_max: float | None = None
    x_max: float | None = None
    chunk_size: int = 1024

    def __post_init__(self) -> None:
        owner = "RunSettings"
        object.__setattr__(self, "params", check_any_params(self.params, f"{owner}.params"))
        object.__setattr__(self, "controller", check_controller(self.controller, f"{owner}.controller"))
        _check_same_plant(self.controller, self.params)
        if not isinstance(self.tolerance, Tolerance):
            raise InputTypeError(f"{owner}.tolerance must be a pendulum.Tolerance, got {type(self.tolerance).__name__}")
        if self.method is not None and self.method not in _adaptive_methods():
            raise InputError(
                f"{owner}.method must be None (the package's default) or a method of simulate_batch with error "
                f"control (rtol, atol), one of {', '.join(map(repr, _adaptive_methods()))}; got {self.method!r}"
            )
        object.__setattr__(self, "t_final", positive(f"{owner}.t_final", self.t_final, "s"))
        object.__setattr__(self, "output_dt", positive(f"{owner}.output_dt", self.output_dt, "s"))
        if self.output_dt > self.t_final:
            raise InputError(
                f"{owner}.output_dt ({self.output_dt:g} s) must not exceed RunSettings.t_final ({self.t_final:g} s)"
            )
        for name in ("rtol", "atol"):
            object.__setattr__(self, name, positive(f"{owner}.{name}", getattr(self, name)))
        for name, unit in (("u_max", "N"), ("x_max", "m")):
            value = limit(owner, name, getattr(self, name), unit=unit, allow_inf=True)
            object.__setattr__(self, name, None if value == math.inf else value)  # inf: no limit
        object.__setattr__(self, "chunk_size", count(f"{owner}.chunk_size", self.chunk_size))
        states = self.plant.n_states
        values = self.chunk_size * self.n_points * states
        if values > MAX_OUTPUT_VALUES:  # the trajectories of one chunk, held while its metrics are computed
            raise InputError(
                f"{owner}.chunk_size: {self.chunk_size} runs x {self.n_points} output times x {states} states is "
                f"{values:.3g} numbers, more than the limit of {MAX_OUTPUT_VALUES:.3g}; use a smaller chunk_size "
                "or a larger output_dt"
            )

    @property
    def plant(self) -> Plant:
        """The plant of :attr:`params` (:func:`pendulum.model.plant_of`)."""
        return plant_of(self.params)

    @property
    def n_points(self) -> int:
        """Output times per run, ``t_final / output_dt + 1`` rounded up."""
        return math.ceil(self.t_final / self.output_dt - 1e-9) + 1

    def replace(self, **changes) -> RunSettings:
        """A copy with the fields ``changes`` replaced, checked as when built.

        Parameters
        ----------
        **changes
            New values of fields (``t_final=10.0``, ``u_max=50.0``, ...).

        Returns
        -------
        RunSettings

        Raises
        ------
        InputError
            For a bad value; an :class:`~pendulum.errors.InputTypeError` for a name that is not a field.

        Examples
        --------
        >>> RunSettings().replace(t_final=5.0, chunk_size=64).t_final
        5.0
        >>> RunSettings().replace(tfinal=5.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        pendulum.errors.InputTypeError: RunSettings has no field 'tfinal'; its fields are t_final, params, ...
        """
        unknown = [name for name in changes if name not in SETTINGS_FIELDS]
        if unknown:
            raise InputTypeError(
                f"RunSettings has no field {unknown[0]!r}; its fields are {', '.join(SETTINGS_FIELDS)}"
            )
        return replace(self, **changes)


#: Names of the :class:`RunSettings` fields, in order.
SETTINGS_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(RunSettings))


def check_any_params(value: object, name: str = "params"):
    """``value`` if it is a plant's parameters (:class:`pendulum.Params` or ``pendulum.plant(name).Params()``),
    else an InputTypeError naming ``name``.

    Examples
    --------
    >>> check_any_params("M=1")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputTypeError: params must be a pendulum.Params or another plant's \
(pendulum.plant(name).Params()), got str
    """
    if isinstance(value, Params):
        return value
    try:
        plant_of(value)
    except InputTypeError:
        raise InputTypeError(
            f"{name} must be a pendulum.Params or another plant's (pendulum.plant(name).Params()), "
            f"got {type(value).__name__}"
        ) from None
    return value


def _check_same_plant(controller: Controller, params) -> None:
    """InputTypeError naming both plants unless ``controller`` is written for the plant of ``params``."""
    wanted, owner = controller_plant(controller), plant_of(params)
    if wanted is not owner:
        raise InputTypeError(
            f"RunSettings.controller {controller.name!r} is written for the {wanted.name!r} plant, but "
            f"RunSettings.params are the {owner.name!r} plant's; give a controller of the {owner.name!r} plant "
            f"(e.g. pendulum.LQR(params=...)) or params=pendulum.plant({wanted.name!r}).Params()"
        )


def check_settings(settings: object, name: str = "settings") -> RunSettings:
    """``settings`` if it is a :class:`RunSettings`, else an InputTypeError naming ``name`` and the remedy."""
    if not isinstance(settings, RunSettings):
        hint = " (pass RunSettings(**that_dict))" if isinstance(settings, dict) else ""
        raise InputTypeError(
            f"{name} must be a pendulum.studies.RunSettings, got {type(settings).__name__}{hint}; the horizon, "
            "plant, controller, tolerances and limits of a study go there, e.g. settings=RunSettings(t_final=10.0)"
        )
    return settings


def simulator_method(method: str | None) -> tuple[str | None, str]:
    """What a study passes to ``simulate_batch(method=)`` for ``RunSettings.method``, and the name it records.

    The one place a study turns its ``method`` into the simulator's: ``(passed, name)``, where
    ``passed`` goes to :func:`pendulum.simulate_batch` (None: the package's default method) and
    ``name`` is the method that runs, which the Dataset's ``attrs["integrator"]`` records.

    Examples
    --------
    >>> simulator_method("dop853")
    ('dop853', 'dop853')
    """
    if method is not None:
        return method, method
    from pendulum.simulation import default_method

    return None, default_method(warn=False).name


def _adaptive_methods() -> tuple[str, ...]:
    """The names of the methods of :func:`pendulum.simulate_batch` with error control (they take ``rtol``/``atol``)."""
    from pendulum import simulation

    return tuple(name for name, m in simulation.METHODS.items() if m.adaptive)


def positive(name: str, value, unit: str = "") -> float:
    """``value`` as a positive finite float, else InputError naming ``name`` (InputTypeError if not a number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"{name} must be a number, got {type(value).__name__}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive finite number{' of ' + unit if unit else ''}, got {value!r}")
    return value


def count(name: str, value, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``, else InputError (InputTypeError for a non-integer) naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"{name} must be an integer, got {type(value).__name__}")
    if value < minimum:
        raise InputError(f"{name} must be at least {minimum}, got {value}")
    return int(value)


def check_runs(runs: int, what: str) -> None:
    """InputError naming ``what`` if a study of ``runs`` runs exceeds :data:`MAX_STUDY_RUNS`."""
    if runs > MAX_STUDY_RUNS:
        raise InputError(
            f"{what}: {runs:,} runs is more than the limit of {MAX_STUDY_RUNS:,} per study; ask for a smaller grid"
        )


def _numpy_law(controller: Controller):
    """The generated numpy expressions of ``controller``'s law, or None unless its law *is* the emitted one.

    Keyed on what the model layer says the controller is (``emitted``) and on the law itself (the same
    generated Function, or one with the same content hash), never on ``law.name()``: a user's
    Function may be named ``f`` or ``u_unified`` and compute something else.
    """
    law = controller.law()
    emitted = controller.emitted
    if not isinstance(emitted, str) or f"u_{emitted}" not in FUNCTION_NAMES:
        return None
    generated = casadi_function(f"u_{emitted}")
    if law is not generated and function_key(law) != function_key(generated):
        return None
    return numpy_expressions(f"u_{emitted}")


def _force(controller: Controller, states: np.ndarray, gains: np.ndarray, plants: np.ndarray, u_max) -> np.ndarray:
    """The (saturated) input (B, N) along trajectories (B, N, n): the controller's own law.

    Through the generated numpy expressions where the law is an emitted one (0.12 s against 0.66 s
    through ``evaluate_function`` on a (1024, 1501) chunk of law (9)), else through its CasADi
    Function.  The limit is applied with ``np.clip``, which keeps a NaN force NaN.
    """
    law = controller.law()
    expressions = _numpy_law(controller)
    if expressions is not None:  # the generated numpy expressions broadcast over (B, N) at numpy speed
        columns = np.moveaxis(states, -1, 0)  # (n, B, N)
        (u,) = expressions(columns, gains.T[:, :, None], plants.T[:, :, None])[0]
        u = np.broadcast_to(u, states.shape[:2]).astype(float)
    else:
        batch, n = states.shape[:2]
        rows = states.reshape(-1, states.shape[-1])
        (u,) = evaluate_function(law, rows, np.repeat(gains, n, axis=0), np.repeat(plants, n, axis=0))
        u = u.reshape(batch, n)
    return u if u_max is None else np.clip(u, -u_max, u_max)


def run_chunk(
    settings: RunSettings, x0: np.ndarray, plants: np.ndarray | None = None, threads: int | None = None
) -> dict[str, np.ndarray]:
    """Simulate one chunk of runs and return its per-run variables (:data:`RUN_VARIABLES`), trajectories dropped.

    Top-level and free of shared state, so that it can be sent to any executor.

    Parameters
    ----------
    settings : RunSettings
        Horizon, controller, plant, tolerances, limits.
    x0 : numpy.ndarray, shape (B, n)
        Initial states of the plant of ``settings.params`` (``[x, theta, xdot, thetadot]`` on the cart-pole).
    plants : numpy.ndarray, shape (B, p), optional
        Per-run parameters of that plant, ordered as its ``parameters`` (``[M, m, l, g, beta, J]`` on the
        cart-pole; default: ``settings.params``).
    threads : int, optional
        Threads of the adaptive driver (the result does not depend on it).

    Returns
    -------
    dict of str to numpy.ndarray
        One (B,) array per name of :data:`RUN_VARIABLES`.

    Examples
    --------
    >>> import numpy as np
    >>> out = run_chunk(RunSettings(t_final=10.0), np.array([[0.01, np.pi, 0, 0], [0.0, 0.5, 0, 0]]))
    >>> out["status"].tolist(), out["success"].tolist()
    (['converged', 'converged'], [True, True])
    """
    x0 = np.asarray(x0, dtype=float)
    owner = settings.plant
    roles = owner.roles
    kwargs = {
        "controller": settings.controller,
        "method": simulator_method(settings.method)[0],
        "rtol": settings.rtol,
        "atol": settings.atol,
        "tolerance": settings.tolerance,
        "n_points": settings.n_points,
        "u_max": settings.u_max,
        "threads": threads,
    }
    if plants is None:
        kwargs["params"] = settings.params
    else:  # the plant's default Params say which plant the rows are of
        kwargs["params"], kwargs["plants"] = type(settings.params)(), plants
    if settings.x_max is not None:
        kwargs["x_max"] = settings.x_max
    result = simulate_batch(x0, settings.t_final, **kwargs)
    states, t, x_ref = result.states, result.t, result.x_ref
    with np.errstate(all="ignore"):
        u = _force(settings.controller, states, result.gains, result.params, settings.u_max)
        metrics = metric_arrays(t, states, u, x_ref, roles=roles)
        # the samples reached, and the final state (for a run stopped at the track's edge: the edge)
        final = result.final[:, None, :]
        u_final = _force(settings.controller, final, result.gains, result.params, settings.u_max)
        samples = np.concatenate([states, final], axis=1)
        forces = np.concatenate([u, u_final], axis=1)
        finite = np.isfinite(samples).all(axis=2)  # the samples reached (NaN after an early stop)
        peak_x = np.max(np.where(finite, np.abs(samples[:, :, roles.track]), 0.0), axis=1)
        # np.max, not nanmax: a law that returned NaN at a reached state gives a NaN peak, never 0.0
        peak_force = np.max(np.where(finite, np.abs(forces), 0.0), axis=1)
        bad_force = (finite & ~np.isfinite(forces)).any(axis=1)
        t_stop = np.asarray(result.info.get("t_reached", np.full(len(result), settings.t_final)), dtype=float)
        reached = (t_stop >= settings.t_final) & np.isfinite(result.final).all(axis=1)
        status = result.status.astype(STATUS_DTYPE)
        if settings.x_max is not None:
            status[peak_x > settings.x_max] = "off-track"
        status[bad_force] = "non-finite"  # whatever the simulator made of it, the run's force was not a number
        success = status == "converged"
        settling = np.maximum(metrics["settling_time_x"], metrics["settling_time_theta"])
    return {
        "status": status,
        "success": success,
        "swing_up_time": np.where(reached, metrics["swing_up_time"], np.nan),
        "settling_time": np.where(success, settling, np.nan),
        "peak_force": peak_force,
        "peak_x": peak_x,
        "final_error": np.where(reached, metrics["final_error"], np.nan),
        "t_stop": t_stop,
    }


@dataclass(frozen=True)
class Group:
    """Runs that share their settings (force and track limit): a study is a list of groups."""

    settings: RunSettings
    x0: np.ndarray
    plants: np.ndarray | None = None
    admissible: Callable | None = None  # (plants) -> (B,) bool, evaluated in the chunk

    def __len__(self) -> int:
        return self.x0.shape[0]


def _chunk_task(group: Group, start: int, stop: int, threads: int | None) -> dict[str, np.ndarray]:
    plants = None if group.plants is None else group.plants[start:stop]
    out = run_chunk(group.settings, group.x0[start:stop], plants, threads)
    if group.admissible is not None:
        out["admissible"] = group.admissible(group.settings, plants)
    return out


def run_groups(
    groups: Sequence[Group],
    *,
    executor: Executor | None = None,
    progress: bool = True,
    desc: str = "runs",
    chunk_timeout: float | None = None,
) -> dict[str, np.ndarray]:
    """Every run of ``groups`` in order, chunked, locally or on ``executor``; the per-run variables concatenated.

    Parameters
    ----------
    groups : sequence of Group
        The runs.
    executor : concurrent.futures.Executor, optional
        Where to run the chunks (default: in this process, on all cores).
        Every wait on it is bounded (see :func:`check_chunk_timeout`); a
        dask executor (``Client.get_executor()``) is also watched for the
        loss of its scheduler or of all its workers.
    progress : bool
        Show a progress bar on stderr (only if stderr is a terminal; it
        appears after 1 s).
    desc : str
        Label of the progress bar.
    chunk_timeout : float, optional
        Most seconds to wait on ``executor`` for the next chunk's result
        (default: :func:`default_chunk_timeout` of the largest chunk).

    Returns
    -------
    dict of str to numpy.ndarray
        One (total,) array per variable.

    Raises
    ------
    ClusterError
        If ``executor`` gives no result in ``chunk_timeout`` seconds, loses
        its scheduler or all its workers, or gives up on a chunk.
    """
    if executor is not None and not isinstance(executor, Executor):
        raise InputTypeError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    tasks = [
        (group, start, min(len(group), start + group.settings.chunk_size))
        for group in groups
        for start in range(0, len(group), group.settings.chunk_size)
    ]
    if chunk_timeout is None:
        chunk_timeout = max(default_chunk_timeout(stop - start, group.settings.t_final) for group, start, stop in tasks)
    chunk_timeout = check_chunk_timeout(chunk_timeout)
    total = sum(len(g) for g in groups)
    bar = _progress_bar(total, progress, desc)
    try:
        if executor is None:
            parts = []
            for group, start, stop in tasks:
                parts.append(_chunk_task(group, start, stop, None))
                bar.update(stop - start)
        else:
            futures = [executor.submit(_chunk_task, group, start, stop, 1) for group, start, stop in tasks]
            try:
                _wait_all(futures, [stop - start for _, start, stop in tasks], bar, chunk_timeout, _watch(executor))
            finally:
                for future in futures:
                    future.cancel()  # after a failure or Ctrl-C: drop the chunks not yet started
            parts = [future.result() for future in futures]
    finally:
        bar.close()
    return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}


class ClusterError(PendulumError):
    """The executor of a study stopped giving results: no answer in time, no workers, or a lost scheduler."""


#: Seconds between two looks at a dask cluster while chunks are outstanding.
POLL_INTERVAL = 1.0

#: Seconds a dask cluster may have no workers, with chunks outstanding, before a study fails.  A nanny
#: restarts a dead worker in ~2 s, and a lost worker's chunks then run again elsewhere.  dask's own
#: configuration overrides it: the key ``pendulum.no-workers-grace`` (environment variable
#: ``DASK_PENDULUM__NO_WORKERS_GRACE``).
NO_WORKERS_GRACE = 10.0

#: Seconds a health query to a dask scheduler may take.
SCHEDULER_QUERY_TIMEOUT = 10.0

# One worker thread simulates ~1e-4 s per run and simulated second (1024 runs x 30 s in ~3 s); the
# default bound of a chunk allows 100 times that, plus a minute for starting (imports, compiling the law).
_SECONDS_PER_RUN_SECOND = 1e-2
_START_SECONDS = 60.0


def default_chunk_timeout(runs: int, t_final: float) -> float:
    """The default bound, s, on the wait for one chunk of ``runs`` runs of ``t_final`` s each.

    Examples
    --------
    >>> default_chunk_timeout(1024, 30.0)  # the default chunk of a default study: about 6 minutes
    367.2
    """
    return round(_START_SECONDS + _SECONDS_PER_RUN_SECOND * runs * t_final, 6)


def check_chunk_timeout(value) -> float:
    """``value`` as a positive number of seconds (inf: no bound), else InputError naming ``chunk_timeout``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"chunk_timeout must be a number of seconds, got {type(value).__name__}")
    value = float(value)
    if not value > 0:  # NaN too
        raise InputError(f"chunk_timeout must be a positive number of seconds (inf: no bound), got {value!r}")
    return value


def _wait_all(futures, sizes, bar, chunk_timeout: float, watch) -> None:
    """Wait for every future, each wait bounded; raise the first failure at once."""
    index = {future: i for i, future in enumerate(futures)}
    pending = set(futures)
    last = time.monotonic()  # of the last result (or of the start)
    while pending:
        left = chunk_timeout - (time.monotonic() - last)
        done, pending = wait(pending, timeout=max(0.0, min(POLL_INTERVAL, left)), return_when=FIRST_COMPLETED)
        for future in sorted(done, key=index.__getitem__):
            _result(future, index[future], watch)
            bar.update(sizes[index[future]])
        if done:
            last = time.monotonic()
        elif time.monotonic() - last >= chunk_timeout:
            first = min(map(index.__getitem__, pending))
            where = "the cluster" if watch is not None else "the executor"
            raise ClusterError(
                f"no result from {where} for chunk {first} (of {len(futures)}) in {chunk_timeout:g} s: are its "
                "workers alive and not overloaded? rerun with more workers, a smaller chunk_size or a larger "
                "chunk_timeout"
            )
        if pending and watch is not None:
            watch.check(len(pending))


def _result(future, i: int, watch):
    """The result of chunk ``i``; a cancelled chunk or one the cluster gave up on as ClusterError."""
    try:
        return future.result()
    except CancelledError:
        if watch is not None:
            watch.check(0, lost=True)
        raise ClusterError(f"the executor cancelled chunk {i} of the study (was it shut down?)") from None
    except Exception as error:
        if type(error).__name__ == "KilledWorker":  # distributed.scheduler.KilledWorker
            raise ClusterError(
                f"chunk {i}: the dask cluster gave up on it after its workers died running it ({error}); "
                "check the workers' memory and logs"
            ) from None
        raise


def _watch(executor: Executor):
    """A :class:`_DaskWatch` of a dask ``ClientExecutor``; None for any other executor."""
    client = getattr(executor, "_client", None)  # distributed.cfexecutor.ClientExecutor keeps its Client there
    if client is None or not type(executor).__module__.startswith("distributed"):
        return None
    return _DaskWatch(client)


class _DaskWatch:
    """Looks, at most every :data:`POLL_INTERVAL` s, whether a dask Client still has its scheduler and workers."""

    def __init__(self, client) -> None:
        self.client = client
        self.address = getattr(client.scheduler, "address", None) or "(unknown address)"
        self.last_check = -math.inf
        self.no_workers_since: float | None = None
        import dask

        self.grace = float(dask.config.get("pendulum.no-workers-grace", NO_WORKERS_GRACE))

    def check(self, outstanding: int, *, lost: bool = False) -> None:
        """ClusterError if the scheduler is lost, or has had no workers for ``self.grace`` s."""
        status = getattr(self.client, "status", "running")
        if lost or status != "running":
            raise ClusterError(
                f"lost the connection to the dask scheduler at {self.address} during the study (client "
                f"{status}; its chunks were cancelled): check that the scheduler is running and rerun"
            )
        now = time.monotonic()
        if now - self.last_check < POLL_INTERVAL:
            return
        self.last_check = now
        try:
            identity = self.client.sync(
                self.client.scheduler.identity, n_workers=-1, callback_timeout=SCHEDULER_QUERY_TIMEOUT
            )
        except Exception as error:  # OSError, CommClosedError, TimeoutError, ...: the scheduler is gone
            raise ClusterError(
                f"lost the connection to the dask scheduler at {self.address} during the study "
                f"({type(error).__name__}: {error or 'no answer'}): check that the scheduler is running and rerun"
            ) from None
        if identity.get("workers"):
            self.no_workers_since = None
        elif self.no_workers_since is None:
            self.no_workers_since = now
        elif now - self.no_workers_since >= self.grace:
            raise ClusterError(
                f"the dask cluster at {self.address} has had no workers for {self.grace:g} s with "
                f"{outstanding} chunk(s) of the study outstanding: its workers died or were stopped; "
                "start workers for it and rerun"
            )


def _progress_bar(total: int, progress: bool, desc: str):
    from tqdm import tqdm

    enabled = bool(progress) and sys.stderr is not None and sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit="run", file=sys.stderr, disable=not enabled, delay=1.0, leave=False)


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``k / n``.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Trials, ``n >= 1``.
    confidence : float
        Coverage, in (0, 1) (default 0.95, z = 1.96).

    Returns
    -------
    (float, float)
        Lower and upper bounds, within [0, 1].

    Raises
    ------
    InputError
        If ``n < 1``, ``k`` is outside ``[0, n]`` or ``confidence`` outside (0, 1).

    Examples
    --------
    >>> [round(v, 4) for v in wilson_interval(81, 100)]
    [0.7222, 0.8749]
    >>> round(wilson_interval(0, 10)[1], 4)
    0.2775
    """
    from statistics import NormalDist

    n = count("n", n)
    k = count("k", k, minimum=0)
    if k > n:
        raise InputError(f"k (successes) must not exceed n (trials): got k={k}, n={n}")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence!r}")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = k / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    if k == 0:
        return 0.0, min(1.0, centre + half)
    if k == n:
        return max(0.0, centre - half), 1.0
    return max(0.0, centre - half), min(1.0, centre + half)


def settings_attrs(settings: RunSettings, **extra) -> dict:
    """netCDF-safe attrs (str, int, float) describing how a study was run, plus ``extra``."""
    from pendulum import __version__

    controller = settings.controller
    owner = settings.plant
    gains = dict(zip(controller.gain_names, map(float, np.asarray(controller.vector(), dtype=float)), strict=True))
    attrs = {
        "controller": controller.name,
        "gains": json.dumps(gains),
        "plant_name": owner.name,
        "plant": json.dumps(asdict(settings.params)),
        "t_final": settings.t_final,
        "integrator": simulator_method(settings.method)[1],
        "rtol": settings.rtol,
        "atol": settings.atol,
        "output_dt": settings.output_dt,
        "tolerance": json.dumps(asdict(settings.tolerance)),
        "u_max": math.inf if settings.u_max is None else settings.u_max,
        "x_max": math.inf if settings.x_max is None else settings.x_max,
        "x_max_applied_by": "simulate_batch",
        **_definitions(owner),
        "package_version": __version__,
        "statuses": json.dumps([*STATUSES, *(["off-track"] if "off-track" not in STATUSES else [])]),
    }
    attrs.update(extra)
    return attrs


def _definitions(owner: Plant) -> dict[str, str]:
    """attrs ``success_definition`` and ``final_error_definition`` in the plant's own names."""
    if is_cartpole(owner):
        return {
            "success_definition": "final status 'converged' (within tolerance of upright at x_ref at t_final) "
            "and max |x| <= x_max",
            "final_error_definition": "max(|x - x_ref|, |wrap(theta)|, |xdot|, |thetadot|) at t_final; NaN if stopped",
        }
    names, roles = owner.state_names, owner.roles
    track, rate = names[roles.track], names[roles.track_rate]
    angles = ", ".join(f"|wrap({names[i]} - {up:g})|" for i, up in zip(roles.angles, roles.upright, strict=True))
    rates = ", ".join(f"|{names[i]}|" for i in roles.rates)
    terms = ", ".join(t for t in (f"|{track} - x_ref|", angles, f"|{rate}|", rates) if t)
    return {
        "success_definition": f"final status 'converged' (within tolerance of upright ({owner.upright!r}) with "
        f"{track} at x_ref at t_final) and max |{track}| <= x_max",
        "final_error_definition": f"max({terms}) at t_final; NaN if stopped",
    }


#: CF-style ``(units, long_name)`` of the coordinates a cart-pole study sweeps (xarray's own plots label axes
#: with them; another plant's: :func:`pendulum.studies._plants.coordinate_attrs`).
COORDINATE_ATTRS = CARTPOLE_COORDINATE_ATTRS

#: CF-style ``long_name`` of the per-run variables (definitions in this module's docstring).
RUN_LONG_NAMES = {
    "status": "outcome of the run",
    "success": "converged to upright at x_ref and stayed on the track",
    "swing_up_time": "time after which the pendulum stays in the upper half-plane",
    "settling_time": "2 % settling time of x - x_ref and the wrapped angle",
    "peak_force": "largest |u| (saturated force)",
    "peak_x": "largest |x|",
    "final_error": "distance from upright at x_ref at t_final",
    "t_stop": "time the integration stopped",
    "admissible": "meets the exact local (Routh-Hurwitz) conditions at upright",
}


def add_run_variables(
    dataset, values: dict[str, np.ndarray], dims: tuple[str, ...], shape: tuple[int, ...], owner: Plant
) -> None:
    """Put the per-run arrays on ``dataset`` with dims ``dims`` (reshaped to ``shape``), with CF-style ``units``
    and ``long_name`` on them and on the study's coordinates, in the units of the plant ``owner``."""
    units_of, long_names, coordinates = run_units(owner), _run_long_names(owner), coordinate_attrs(owner)
    for name, array in values.items():
        dataset[name] = (dims, np.asarray(array).reshape(shape))
        unit = units_of.get(name)
        if unit:
            dataset[name].attrs["units"] = unit
        if name in long_names:
            dataset[name].attrs["long_name"] = long_names[name]
    for name in dataset.coords:
        if name in coordinates:
            units, long_name = coordinates[name]
            dataset[name].attrs.setdefault("units", units)
            dataset[name].attrs.setdefault("long_name", long_name)


def _run_long_names(owner: Plant) -> dict[str, str]:
    """:data:`RUN_LONG_NAMES` in the words of the plant ``owner`` (the cart-pole's as they are)."""
    if is_cartpole(owner):
        return RUN_LONG_NAMES
    track = owner.track
    return {
        **RUN_LONG_NAMES,
        "success": f"converged to upright at x_ref and kept |{track}| <= x_max",
        "swing_up_time": "time after which every pendulum angle stays in the upper half-plane",
        "settling_time": f"2 % settling time of {track} - x_ref and the wrapped angles",
        "peak_force": f"largest |{owner.input_name}| (saturated input)",
        "peak_x": f"largest |{track}| (the track coordinate)",
    }


def state_rows(base: Sequence[float], columns: dict[str, np.ndarray], names: Sequence[str] = ()) -> np.ndarray:
    """(B, n) initial states: ``base`` with the named columns (``x0``, ``theta0``, ...) replaced.

    ``names`` are the initial-state coordinates in state order (default: the cart-pole's, :data:`STATE_COORDS`).
    """
    names = tuple(names) or STATE_COORDS
    size = len(next(iter(columns.values())))
    rows = np.tile(np.asarray(base, dtype=float), (size, 1))
    for name, values in columns.items():
        rows[:, names.index(name)] = values
    return rows


#: Names of the cart-pole's initial-state coordinates, in state order (another plant's:
#: :func:`pendulum.studies._plants.state_coords`).
STATE_COORDS: tuple[str, ...] = state_coords(plant_of(Params()))

#: Names of the cart-pole's plant coordinates, in parameter order.
PLANT_COORDS: tuple[str, ...] = PARAM_NAMES
