"""Fixed-step classical RK4: one run on CasADi's graph, a batch in compiled C (CasADi-generated, mapped over
the runs on all cores), or numpy-vectorised where no compiler is found (see :mod:`pendulum.simulation._compiled`)."""

from __future__ import annotations

import math
import os
import warnings
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.model import ClosedLoop, evaluate_function
from pendulum.simulation import _compiled as compiled
from pendulum.simulation._cache import CompilerError, find_compiler
from pendulum.simulation._compiled import rk4_graph
from pendulum.simulation._limits import check_steps, rk4_unstable
from pendulum.simulation._methods._base import Method, Outcome, Runs, Settings

__all__ = ["RK4", "RK4_NUMPY", "available_threads", "rk4_grid"]


# Output states (of 4 numbers) per threaded call of the compiled map.
_MAX_OUTPUTS_PER_CALL = 250_000


def available_threads() -> int:
    """The CPUs this process may run on (the default thread count of :func:`pendulum.simulate_batch`).

    Examples
    --------
    >>> import os
    >>> available_threads() <= (os.cpu_count() or 1)
    True
    """
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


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


@lru_cache(maxsize=64)
def _mapped(function: ca.Function, batch: int, threads: int) -> ca.Function:
    return function.map(batch, "thread", threads) if threads > 1 else function.map(batch, "serial")


def _rk4_unstable_runs(
    loop, states0: np.ndarray, rows: np.ndarray, param_rows: np.ndarray, x_ref: np.ndarray, h: float, batch: int
) -> tuple[np.ndarray, str | None]:
    """The runs (B,) whose RK4 step ``h`` is beyond the stability limit of the closed loop near them, and the
    message (None if no run is concerned); see :func:`pendulum.simulation.rk4_unstable`.

    The closed-loop Jacobian is evaluated at every run's initial state and at the plant's equilibria (the
    cart-pole's upright and hanging states) at its x_ref (once per distinct input: a shared plant and gains
    give one point per equilibrium)."""
    n, track = loop.n_states, loop.plant.roles.track
    n_start = 1 if max(states0.shape[0], rows.shape[0], param_rows.shape[0]) == 1 else batch
    n_eq = 1 if max(rows.shape[0], param_rows.shape[0]) == 1 else batch
    equilibria = []
    for point in loop.plant.equilibria.values():
        at = np.broadcast_to(point, (n_eq, n)).copy()
        at[:, track] += np.broadcast_to(x_ref, (n_eq,))
        equilibria.append(at)
    points = np.concatenate([np.broadcast_to(states0, (n_start, n)), *equilibria])
    sizes = (n_start, *(n_eq for _ in equilibria))
    per_point = [np.concatenate([np.broadcast_to(r, (m, r.shape[1])) for m in sizes]) for r in (rows, param_rows)]
    with np.errstate(all="ignore"):
        (jacobians,) = evaluate_function(loop.jacobian, points, *per_point)
        bad, largest, fastest = rk4_unstable(jacobians.reshape(-1, n, n), h)
    start, *at_equilibria = np.split(bad, np.cumsum(sizes)[:-1])
    near = np.logical_or.reduce(at_equilibria)
    bad = np.broadcast_to(start, (batch,)) | np.broadcast_to(near, (batch,))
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
    events = np.empty((batch, 2 + loop.n_states)) if track else None
    # CasADi builds the (dense) sparsity of a mapped output explicitly, which costs seconds for
    # tens of millions of entries; so long trajectories are mapped in chunks of runs (a loop over
    # chunks, each chunk one threaded call).
    chunk = batch if batch * n_out <= _MAX_OUTPUTS_PER_CALL else max(1, _MAX_OUTPUTS_PER_CALL // n_out)
    contiguous = out.flags.c_contiguous
    piece = None if contiguous else np.empty((min(chunk, batch), n_out, loop.n_states))  # then copied into `out`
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


class Rk4(Method):
    """Classical RK4 at a fixed step ``dt`` (or slightly less: every output time is hit, see :func:`rk4_grid`)."""

    adaptive = False
    batched = True
    events = "after each step; the crossing inside it on the cubic Hermite interpolant, by the one locator (_events)"
    needs_compiler = False
    grid_free_metrics = False

    def __init__(self, name: str, summary: str, backend: str) -> None:
        self.name, self.summary, self.backend = name, summary, backend

    def step(self, runs: Runs, settings: Settings) -> tuple[int, float]:
        return rk4_grid(runs.t_final, runs.t_out.size + 1, settings.dt)

    def accuracy_problems(self, runs: Runs, settings: Settings) -> tuple[np.ndarray, list[str]]:
        _, h = self.step(runs, settings)
        bad, problem = _rk4_unstable_runs(runs.loop, runs.x0, runs.gains, runs.plants, runs.x_ref, h, runs.batch)
        return bad, [] if problem is None else [problem]

    def integrate(self, runs: Runs, settings: Settings, out: np.ndarray) -> Outcome:
        steps, h = self.step(runs, settings)
        n_out, batch = runs.t_out.size, runs.batch
        x_max = None if runs.x_max == math.inf else runs.x_max
        events = None
        with np.errstate(all="ignore"):
            if self.backend == "graph" and runs.single:
                record = _rk4_chunks(runs.loop, steps, runs.x0[0], runs.gains[0], runs.plants[0], h, x_max, out=out[0])
                events = None if x_max is None else record[None]
            else:
                events = self._batch(runs, steps, h, x_max, out)
        final = out[:, -1, :].copy()
        code = np.full(batch, "ok", dtype="<U14")
        t_reached = np.full(batch, runs.t_final)
        if events is not None:  # on a track: where each run left it, and NaN after that
            t_off, event_states = compiled.track_events(runs.loop, events, final, runs.gains, runs.plants, h, x_max)
            off = ~np.isnan(t_off)
            final[off], code[off], t_reached[off] = event_states[off], "off-track", t_off[off]
            out[runs.t_out[None, :] > np.where(off, t_off, np.inf)[:, None]] = np.nan
        bad = ~np.isfinite(final).all(axis=1) & (code == "ok")
        for i in np.flatnonzero(bad):  # stopped at the last finite output (RK4 cannot say where in between)
            first = int(np.argmin(np.isfinite(out[i]).all(axis=1)))
            code[i] = "non-finite"
            t_reached[i], final[i] = (
                (0.0, runs.row("x0", i)) if first == 0 else (runs.t_out[first - 1], out[i, first - 1])
            )
            out[i, first:] = np.nan
        steps_taken = np.full(batch, steps * n_out, dtype=np.int64)
        return Outcome(code=code, t_reached=t_reached, final=final, stats={"nsteps": steps_taken}, h=h)

    def _batch(self, runs: Runs, steps: int, h: float, x_max: float | None, out: np.ndarray) -> np.ndarray | None:
        """The batch by the compiled map (the numpy RK4 where there is no compiler or it fails); the events."""
        n_out = runs.t_out.size
        if self.backend != "numpy":
            compiler = find_compiler()
            reason = "no C compiler (gcc or cc) found" if compiler is None else None
            if compiler is not None:
                try:
                    return _run_compiled(
                        runs.loop, compiler, steps, n_out, h, runs.batch, runs.x0, runs.gains, runs.plants,
                        runs.threads, x_max, out=out,
                    )  # fmt: skip
                except CompilerError as error:
                    reason = str(error)
            warnings.warn(
                f"pendulum: {reason}; method='rk4' uses the slower numpy RK4 ('rk4-numpy')",
                RuntimeWarning,
                stacklevel=4,
            )
        x0_columns = np.broadcast_to(runs.x0.T, (runs.loop.n_states, runs.batch))
        gains, plants = runs.gains.T, runs.plants.T
        if x_max is None:
            compiled.rk4_numpy(runs.loop, x0_columns, gains, plants, h, steps, n_out, out=out)
            return None
        _, events = compiled._rk4_numpy_tracked(runs.loop, x0_columns, gains, plants, h, steps, n_out, x_max, out=out)
        return events


RK4 = Rk4("rk4", "classical fixed-step Runge-Kutta 4 (a batch in compiled C; numpy where no compiler)", "graph")
RK4_NUMPY = Rk4("rk4-numpy", "classical fixed-step Runge-Kutta 4, numpy-vectorised over the runs", "numpy")
