"""The adaptive methods in compiled C: DOPRI5, DOP853, BDF and AUTO (the driver of ``pendulum/simulation/c``,
through :mod:`pendulum.simulation._adaptive`)."""

from __future__ import annotations

import math

import numpy as np

from pendulum.model import ClosedLoop
from pendulum.simulation import _adaptive
from pendulum.simulation._methods._base import Method, Outcome, Runs, Settings

__all__ = ["AUTO", "BDF", "DOP853", "DOPRI5", "Adaptive"]

# Output states per call of the driver when the trajectories are kept in a non-contiguous array (64 MB of
# float64): such a batch is integrated in calls over this many outputs' worth of runs, each copied into place.
_MAX_OUTPUTS_PER_CALL = 2_000_000

# Dense-output samples per accepted step for the grid-free metrics (theta = k/8, k = 1..8): the track event
# samples a step at the same points.
_SAMPLES_PER_STEP = 8


class Adaptive(Method):
    """An adaptive method of the compiled driver (each run its own steps; output times by dense output)."""

    adaptive = True
    batched = True
    events = "dense output: 8 samples per step, then the Illinois method to 2^-50 of the step"
    needs_compiler = True
    grid_free_metrics = True

    def __init__(self, name: str, summary: str, implicit: bool = False) -> None:
        self.name, self.summary, self.implicit = name, summary, implicit

    def prepare(self, loop: ClosedLoop) -> None:
        _adaptive._library(loop, _adaptive._compiler_for(self.name))

    def _settings(self, owner: str, **options) -> Settings:
        settings = super()._settings(owner, **options)
        _adaptive._tolerance("rtol", settings.rtol, _adaptive._MIN_RTOL)  # SciPy's floor of rtol
        return settings

    def integrate(self, runs: Runs, settings: Settings, out: np.ndarray) -> Outcome:
        compiler = _adaptive._compiler_for(self.name)
        if runs.batch == 1:  # one run: straight into the driver, its outcome in Python numbers
            one = self._one(runs, settings, compiler, 0, out)
            stats = {
                "nsteps": (one.accepted,),
                "nfevals": (one.evaluations,),
                "netfails": (one.rejected,),
                "njevals": (one.jacobians,),
            }
            return Outcome(code=(one.status,), t_reached=(one.t_reached,), final=(one.final,), stats=stats)
        result = self._batch(runs, settings, out, compiler)
        stats = {
            "nsteps": result.accepted,
            "nfevals": result.evaluations,
            "netfails": result.rejected,
            "njevals": result.jacobians,
        }
        return Outcome(code=np.asarray(result.status), t_reached=result.t_reached, final=result.final, stats=stats)

    def _one(self, runs: Runs, settings: Settings, compiler: str, i: int, out: np.ndarray, **trace):
        """Run ``i`` alone, into ``out`` (1, n_out, 4), as an :class:`~pendulum.simulation._adaptive.OneRun`;
        ``trace``: the driver's trace options."""
        return _adaptive._run_one(
            runs.loop, compiler, self.name, runs.row("x0", i), runs.row("gains", i), runs.row("plants", i),
            runs.t_out, settings.rtol, settings.atol, settings.max_steps, runs.x_max, out=out[0], **trace,
            runaway=runs.runaway, x_ref=float(runs.row("x_ref", i)),
        )  # fmt: skip

    def _batch(self, runs: Runs, settings: Settings, out: np.ndarray, compiler: str):
        options = {
            "compiler": compiler, "method": self.name, "rtol": settings.rtol, "atol": settings.atol,
            "max_steps": settings.max_steps, "runaway": runs.runaway, "threads": runs.threads, "x_max": runs.x_max,
        }  # fmt: skip
        rows = (runs.x0, runs.gains, runs.plants, runs.x_ref)
        batch, n_out = out.shape[:2]
        if out.flags.c_contiguous or batch * n_out <= _MAX_OUTPUTS_PER_CALL:
            result = _adaptive.integrate_adaptive(runs.loop, *rows[:3], runs.t_out, x_ref=rows[3], **options)
            out[:] = result.states
            return result
        per_call = max(1, _MAX_OUTPUTS_PER_CALL // n_out)
        names = ("status", "t_reached", "final", "accepted", "rejected", "evaluations", "jacobians")
        parts = []  # the statistics of each call (not its states: they are copied, then freed)
        for a in range(0, batch, per_call):
            b = min(batch, a + per_call)
            part = [r if r.shape[0] == 1 else r[a:b] for r in rows]
            result = _adaptive.integrate_adaptive(runs.loop, *part[:3], runs.t_out, x_ref=part[3], **options)
            out[a:b] = result.states
            parts.append({name: getattr(result, name) for name in names})
            del result
        return _adaptive.AdaptiveRuns(
            states=out, **{name: np.concatenate([part[name] for part in parts]) for name in names}
        )

    def samples(self, runs: Runs, settings: Settings, i: int) -> tuple[np.ndarray, np.ndarray]:
        # The run again, alone, with the trace on: the driver's arithmetic does not depend on the batch, so
        # these are the steps the run took.  Every accepted step gives its 8 dense-output samples.
        compiler = _adaptive._compiler_for(self.name)
        capacity = (settings.max_steps + 1) * _SAMPLES_PER_STEP
        scratch = np.empty((1, runs.t_out.size, runs.loop.n_states))
        result = self._one(
            runs, settings, compiler, i, scratch, trace_capacity=capacity, trace_samples=_SAMPLES_PER_STEP
        )
        trace = result.trace
        t = np.concatenate([[0.0], trace[:, 0]])
        states = np.concatenate([runs.row("x0", i)[None, :], trace[:, 1 : 1 + runs.loop.n_states]])
        if result.status != "ok" and math.isfinite(result.t_reached):
            keep = t <= result.t_reached  # an early stop: samples up to the event, then the event
            t, states = np.append(t[keep], result.t_reached), np.concatenate([states[keep], [result.final]])
        return t, states


DOPRI5 = Adaptive("dopri5", "Dormand-Prince 5(4) with its 4th-order dense output (SciPy's RK45)")
DOP853 = Adaptive("dop853", "Dormand-Prince 8(5,3) with its 7th-order dense output (SciPy's DOP853)")
BDF = Adaptive("bdf", "SciPy's variable-order BDF (orders 1-5, NDF), Newton with the exact Jacobian", implicit=True)
AUTO = Adaptive(
    "auto", "DOP853 while the run is not stiff, BDF where it is, as DOP853's own stages detect it", implicit=True
)
