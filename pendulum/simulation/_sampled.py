"""Sampled-data runs: the controller sampled every ``sample_time`` and its input held between samples.

A digital controller and a lab rig work this way: at ``t_k = k * sample_time`` the controller reads the
state and sets the input, which stays constant (a zero-order hold) until ``t_{k+1}``.  The plant is
integrated by CVODES (SUNDIALS, adaptive BDF) on its open-loop dynamics with the held input as a parameter,
from each sample time and output time to the next, so the output grid and the samples both fall on
integration boundaries.

What the controller is asked at each sample:

- a controller with a ``sample(t, state)`` method (a time-varying or optimising controller: trajectory LQR,
  MPC) is called with the sample time and the state, and returns the input;
- any other controller's law is evaluated there (its composed ``force``, with the limit ``u_max``).

Either way the input is clipped to ``u_max`` (a non-finite input is not, and stops the run "non-finite").
Between samples the run stops as a continuous one does: where the state becomes non-finite, where the
track coordinate or its rate passes the runaway bound, or where the track coordinate reaches ``x_max``
(located inside the integration interval by the methods' one locator on CVODES' solution).
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.errors import InputError
from pendulum.model import Plant, casadi_function
from pendulum.simulation._events import first_crossing

__all__ = ["SampledRun", "run_sampled"]


@lru_cache(maxsize=32)
def _span(plant: Plant, rtol: float, atol: float, max_steps: int) -> ca.Function:
    """CVODES over one span of any length T of the open-loop plant with a held input: the ODE in s = t / T on
    [0, 1], with p = [u, params, T]."""
    f = casadi_function("f") if plant.name == "cartpole" and plant.n_states == 4 else plant.dynamics_function
    x = ca.SX.sym("x", plant.n_states)
    p = ca.SX.sym("p", 1 + len(plant.parameters) + 1)
    ode = p[-1] * f(x, p[0], p[1:-1])
    options = {
        "reltol": rtol, "abstol": atol, "max_num_steps": max_steps, "disable_internal_warnings": True,
        "show_eval_warnings": False,
    }  # fmt: skip
    return ca.integrator("pendulum_zoh_span", "cvodes", {"x": x, "p": p, "ode": ode}, 0.0, 1.0, options)


class SampledRun:
    """What :func:`run_sampled` returns: the output states, the held input at each output time, how the run
    stopped, and the controller's compute time per sample."""

    def __init__(self, states, u, code, t_reached, final, samples, controller_s, detail=None) -> None:
        self.states, self.u, self.code, self.t_reached, self.final = states, u, code, t_reached, final
        self.samples, self.controller_s, self.detail = samples, controller_s, detail


def run_sampled(
    *, plant: Plant, controller, force, gains: np.ndarray, params: np.ndarray, x0: np.ndarray, t: np.ndarray,
    sample_time: float, u_max: float | None, x_max: float | None, x_ref: float, runaway: float, rtol: float,
    atol: float, max_steps: int,
) -> SampledRun:  # fmt: skip
    """Integrate one sampled-data run over the output times ``t`` (t[0] = 0), see the module's docstring.

    ``force`` is the composed closed loop's force Function (used for controllers without ``sample``)."""
    span = _span(plant, rtol, atol, max_steps)
    roles = plant.roles
    t_final = float(t[-1])
    n_samples = math.floor(t_final / sample_time * (1 + 1e-12)) + 1
    sample_times = np.arange(n_samples) * sample_time
    # every boundary: the output times and the sample times, in order (a sample time that is an output time
    # to rounding is one boundary)
    boundaries = np.union1d(t, sample_times[sample_times < t_final])
    boundaries = boundaries[np.concatenate([[True], np.diff(boundaries) > 1e-12 * max(1.0, t_final)])]
    states = np.full((t.size, plant.n_states), np.nan)
    held = np.full(t.size, np.nan)
    state = np.array(x0, dtype=float)
    sampler = getattr(controller, "sample", None)
    timings: list[float] = []
    u = math.nan
    next_sample = 0
    out = 0
    base = np.asarray(params, dtype=float)

    def choose(at: float, now: np.ndarray) -> float:
        start = time.perf_counter()
        if sampler is not None:
            value = float(sampler(at, now.copy()))
        else:
            value = float(np.asarray(force(now, gains, base)).ravel()[0])
        timings.append(time.perf_counter() - start)
        if u_max is not None and math.isfinite(value):
            value = min(max(value, -u_max), u_max)
        return value

    code, t_reached, detail = "ok", t_final, None
    for k, t_k in enumerate(boundaries):
        if next_sample < n_samples and t_k >= sample_times[next_sample] - 1e-12 * max(1.0, t_final):
            u = choose(float(sample_times[next_sample]), state)
            next_sample += 1
            if not math.isfinite(u):
                code, t_reached = "non-finite", float(t_k)
                break
        while out < t.size and t[out] <= t_k + 1e-12 * max(1.0, t_final):
            states[out], held[out] = state, u
            out += 1
        if k + 1 == boundaries.size:
            break
        h = float(boundaries[k + 1] - t_k)
        p = np.concatenate([[u], base, [h]])
        try:
            end = np.asarray(span(x0=state, p=p)["xf"]).ravel()
        except RuntimeError as error:
            code, t_reached, detail = "solver_error", float(t_k), str(error).splitlines()[-1]
            break
        if not np.isfinite(end).all():
            code, t_reached = "non-finite", float(t_k)
            break
        if x_max is not None:
            crossing = _crossing(span, state, end, p, h, x_max, roles.track, roles.track_rate, plant, u, base)
            if crossing is not None:
                theta, at = crossing
                code, t_reached, state = "off-track", float(t_k + theta * h), at
                break
        if abs(end[roles.track] - x_ref) > runaway or abs(end[roles.track_rate]) > runaway:
            code, t_reached, state = "runaway", float(boundaries[k + 1]), end
            break
        state = end
    return SampledRun(states, held, code, t_reached, tuple(state.tolist()), next_sample, np.array(timings), detail)


def _crossing(span, start, end, p, h, x_max, track, rate, plant, u, base):
    """Where the track coordinate first reaches ``x_max`` on the span from ``start`` to ``end`` (None if it does
    not): the adaptive driver's bound decides whether to look, the one locator finds it on CVODES' solution."""
    if abs(end[track]) <= x_max:
        f = plant.dynamics_function
        v0 = abs(float(f(start, u, base)[track]))
        v1 = abs(float(f(end, u, base)[track]))
        bound = max(abs(start[track]), abs(end[track])) + 3.0 * 4.0 / 27.0 * h * (v0 + v1)
        if bound < x_max:
            return None

    def state_at(theta: float) -> np.ndarray:
        return np.asarray(span(x0=start, p=np.concatenate([p[:-1], [theta * h]]))["xf"]).ravel()

    return first_crossing(state_at, start, end, x_max, track)


def check_sample_time(value, t_final: float) -> float:
    """``value`` as a positive sample time no longer than ``t_final``, else an InputError naming it."""
    from pendulum._validate import real_number

    sample_time = real_number("simulate", "sample_time", value)
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise InputError(f"sample_time must be a positive number of seconds, got {value!r}")
    if sample_time > t_final:
        raise InputError(f"sample_time = {sample_time:g} s is longer than t_final = {t_final:g} s")
    if t_final / sample_time > 1e7:
        raise InputError(f"sample_time = {sample_time:g} s gives more than 1e7 samples over t_final = {t_final:g} s")
    return sample_time
