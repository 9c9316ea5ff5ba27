"""CVODES (SUNDIALS' variable-order BDF with Newton iterations on CasADi's exact Jacobian), through
``casadi.integrator``: the method that needs no C compiler."""

from __future__ import annotations

import re
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.model import ClosedLoop
from pendulum.simulation._events import first_crossing
from pendulum.simulation._methods._base import Method, Outcome, Runs, Settings

__all__ = ["CVODES"]


class _Failed(Exception):
    """A CVODES run that stopped: its stop code, the time reached, CVODES' words, and the outputs written."""

    def __init__(self, code: str, t_reached: float, detail: str, written: int) -> None:
        super().__init__(detail)
        self.code, self.t_reached, self.detail, self.written = code, t_reached, detail, written


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _cvodes(loop: ClosedLoop, t_final: float, n_points: int, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES on the composed closed loop with the output grid baked in; one per configuration."""
    k = loop.n_gains
    x, p = ca.SX.sym("x", loop.n_states), ca.SX.sym("p", k + loop.rhs.nnz_in(2))  # p = [gains (k), params]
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
        "show_eval_warnings": False,  # a non-finite state is reported once, in the run's status
    }


@lru_cache(maxsize=128)
def _cvodes_span(loop: ClosedLoop, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES over one span of any length T: the ODE in s = t / T on [0, 1], T the last parameter.

    So that the track event of a CVODES run can be located inside an output interval by root finding
    over T, with one integrator (a CasADi integrator has its output times built in)."""
    k = loop.n_gains
    x, p = ca.SX.sym("x", loop.n_states), ca.SX.sym("p", k + loop.rhs.nnz_in(2) + 1)  # p = [gains, params, T]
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
    x, p = ca.SX.sym("x", loop.n_states), ca.SX.sym("p", k + loop.rhs.nnz_in(2) + 1)  # p = [gains, params, T]
    grid = [j / outputs for j in range(1, outputs + 1)]
    ode = p[-1] * loop.rhs(x, p[:k], p[k:-1])
    options = _cvodes_options(rtol, atol, max_steps)
    return ca.integrator("pendulum_cvodes_chunk", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, grid, options)


def _cvodes_run(
    loop: ClosedLoop, t_final: float, state0: np.ndarray, gains: np.ndarray, plant: np.ndarray, rtol: float,
    atol: float, max_steps: int, out: np.ndarray,
) -> dict:  # fmt: skip
    """CVODES from t = 0 over ``out.shape[0]`` equal output intervals to ``t_final``, into ``out`` (n_out, 4);
    the solver's statistics, or a _Failed with the stop code, the time reached and CVODES' words."""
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
            flag = found.group(1) if found else ""
            detail = f"CVODES returned {flag}" if found else str(error).splitlines()[-1]
            # RHSFUNC: the closed loop evaluated to NaN/inf (a failed law); TOO_MUCH_WORK: max_num_steps
            code = "non-finite" if "RHSFUNC" in flag else "max_steps" if "TOO_MUCH_WORK" in flag else "solver_error"
            tcur = float(buffer.stats().get("tcur", 0.0))  # the last output time reached
            t_reached = tcur if length is None else a * (t_final / n_out) + tcur * length
            # the outputs completed before the failure (tcur is the last output time reached)
            written = a + int(tcur * (b - a) + 1e-9) if length else int(tcur / (t_final / n_out) + 1e-9)
            raise _Failed(code, t_reached, detail, written) from None
        stats = buffer.stats()
        for key in totals:
            totals[key] += stats[key]
        start_state = out[b - 1].copy()
    return totals


def _cvodes_track_event(
    loop: ClosedLoop, t: np.ndarray, states: np.ndarray, gains: np.ndarray, plant: np.ndarray, x_max: float,
    rtol: float, atol: float, max_steps: int,
) -> tuple[float, np.ndarray] | None:  # fmt: skip
    """Where a CVODES run first leaves the track ``|x| <= x_max``, or None.

    An output interval is searched when its end is off the track or when the cubic Hermite bound
    ``max(|x0|, |x1|) + 4/27 h (|xdot0| + |xdot1|)`` of x over it, with a safety factor of 3, reaches
    ``x_max`` (the adaptive driver's rule); the first such interval in which
    :func:`pendulum.simulation._events.first_crossing` (the compiled driver's locator) finds the cart off
    the track holds the event, the state at a fraction of the interval coming from integrating from its
    start for that duration (:func:`_cvodes_span`)."""
    roles = loop.plant.roles
    x, xdot = np.abs(states[:, roles.track]), np.abs(states[:, roles.track_rate])
    h = np.diff(t)
    bound = np.maximum(x[:-1], x[1:]) + 3.0 * 4.0 / 27.0 * h * (xdot[:-1] + xdot[1:])
    suspects = np.flatnonzero((x[1:] > x_max) | (bound >= x_max))
    if suspects.size == 0:
        return None
    span = _cvodes_span(loop, rtol, atol, max_steps)
    base = np.concatenate([gains, plant])
    for i in suspects:

        def state_at(theta: float, i: int = i) -> np.ndarray:
            return np.asarray(span(x0=states[i], p=np.append(base, theta * h[i]))["xf"]).ravel()

        found = first_crossing(state_at, states[i], states[i + 1], x_max, roles.track)
        if found is not None:
            return float(t[i] + found[0] * h[i]), found[1]
    return None


class Cvodes(Method):
    """CVODES on each run, one after the other (the fallback where no C compiler is found)."""

    name = "cvodes"
    summary = "SUNDIALS CVODES: variable-order BDF, Newton on CasADi's exact Jacobian (no compiler needed)"
    adaptive = True
    batched = False
    events = "each output interval whose cubic Hermite bound of x reaches the edge, by the one locator (_events)"
    needs_compiler = False
    grid_free_metrics = False
    implicit = True

    def integrate(self, runs: Runs, settings: Settings, out: np.ndarray) -> Outcome:
        batch = runs.batch
        code = np.full(batch, "ok", dtype="<U14")
        t_reached = np.full(batch, runs.t_final)
        final = np.empty((batch, runs.loop.n_states))
        stats = {key: np.zeros(batch, dtype=np.int64) for key in ("nsteps", "nfevals", "netfails")}
        detail: list[str | None] = [None] * batch
        t = np.concatenate([[0.0], runs.t_out])
        n_out = runs.t_out.size
        for i in range(batch):
            x0, gains, plant = runs.row("x0", i), runs.row("gains", i), runs.row("plants", i)
            try:
                totals = _cvodes_run(
                    runs.loop, runs.t_final, x0, gains, plant, settings.rtol, settings.atol, settings.max_steps,
                    out=out[i],
                )  # fmt: skip
            except _Failed as failure:
                code[i], t_reached[i], detail[i] = failure.code, failure.t_reached, failure.detail
                out[i, max(0, failure.written) :] = np.nan
                written = max(0, min(failure.written, n_out))
                final[i] = out[i, written - 1] if written else x0
                continue
            for key in stats:
                stats[key][i] = totals[key]
            final[i] = out[i, -1]
            if not np.isfinite(final[i]).all():  # stopped at the last finite output
                bad = int(np.argmin(np.isfinite(out[i]).all(axis=1)))
                code[i], t_reached[i] = "non-finite", t[bad]
                final[i] = x0 if bad == 0 else out[i, bad - 1]
                out[i, bad:] = np.nan
                continue
            if runs.x_max != np.inf:
                states = np.concatenate([x0[None], out[i]])
                event = _cvodes_track_event(
                    runs.loop, t, states, gains, plant, runs.x_max, settings.rtol, settings.atol, settings.max_steps
                )
                if event is not None:
                    code[i], t_reached[i], final[i] = "off-track", event[0], event[1]
                    out[i, runs.t_out > event[0]] = np.nan
        return Outcome(code=code, t_reached=t_reached, final=final, stats=stats, detail=detail)


CVODES = Cvodes()
