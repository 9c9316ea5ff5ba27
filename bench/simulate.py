"""Speed of pendulum.simulate and pendulum.simulate_batch against what a user would write with SciPy/numpy.

Run with ``python -m bench simulate`` (or ``make bench``).  Every comparison is
made in this one process, side by side, and reported as a ratio; the
absolute times depend on the machine and its load.

1. 10,000 runs of 10 s at dt = 1e-3, initial angles spread over [-pi, pi]:
   ``pendulum.simulate_batch`` (RK4 in compiled C, thread map) versus a
   hand-written numpy-vectorised RK4 over the batch (and the library's own
   numpy fallback): the same scheme and step, so equal accuracy; equal
   repetitions, interleaved.
2. The first-call cost of the RK4 batch: generating, compiling and loading
   its C code into an empty cache.

Single runs are compared at equal accuracy in ``bench/work_precision.py``.
"""

from __future__ import annotations

import math
import os
import tempfile
import time

import numpy as np

import pendulum
from pendulum.model import closed_loop_of
from pendulum.simulation import _compiled as compiled
from pendulum.simulation import compiled_library

#: Floors of the speedups below (``python -m bench`` exits non-zero under them); the floors of the
#: equal-accuracy comparisons against the compiled peers are in ``bench/floors.py``.
FLOOR_VS_NUMPY_RK4 = 2.5
#: Interleaved rounds of the batch comparison, best of each: this 2-core machine's speed drifts by up to 1.7x
#: over tens of seconds (a busy host), and a contender measured in a slow stretch only is not measured.
ROUNDS = 4

M, m, l, g, beta = 1.0, 1.0, 0.3, 9.81, 1e-4
J = m * l**2 / 3
k1, k2, k3, k4, c, x_ref = 2.0, 140.0, 6.0, 60.0, 3.0, 0.0


def numpy_rhs(s):
    """The same, vectorised over columns of a (4, B) array."""
    x, th, xd, thd = s
    u = k1 * (x - x_ref) + k2 * np.sin(th) + (k3 - c * thd * thd) * xd + k4 * thd
    ct, st = np.cos(th), np.sin(th)
    a11, a12, a22 = M + m, m * l * ct, J + m * l * l
    b1, b2 = u - beta * xd + m * l * st * thd * thd, m * g * l * st
    det = a11 * a22 - a12 * a12
    return np.array([xd, thd, (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det])


def numpy_rk4(x0, h, steps):
    state = x0.copy()
    with np.errstate(all="ignore"):
        for _ in range(steps):
            q1 = numpy_rhs(state)
            q2 = numpy_rhs(state + h / 2 * q1)
            q3 = numpy_rhs(state + h / 2 * q2)
            q4 = numpy_rhs(state + h * q3)
            state = state + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4)
    return state


def best_of(function, repeats: int) -> tuple[float, object]:
    result, best = None, math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def batch_runs(n_runs: int = 10_000) -> dict:
    x0 = np.zeros((n_runs, 4))
    x0[:, 0], x0[:, 1] = 0.01, np.linspace(-math.pi, math.pi, n_runs)
    steps = 10_000
    pendulum.simulate_batch(x0[:10], 10.0, method="rk4", dt=1e-3)  # make sure the library is compiled and loaded
    ours, baseline = math.inf, math.inf
    for _ in range(ROUNDS):  # interleaved, best of each
        seconds, result = best_of(lambda: pendulum.simulate_batch(x0, 10.0, method="rk4", dt=1e-3), 1)
        ours = min(ours, seconds)
        seconds, final = best_of(lambda: numpy_rk4(x0.T.copy(), 1e-3, steps), 1)
        baseline = min(baseline, seconds)
    fallback, _ = best_of(lambda: pendulum.simulate_batch(x0, 10.0, dt=1e-3, method="rk4-numpy"), 1)
    finite = np.isfinite(result.final).all(axis=1) & np.isfinite(final.T).all(axis=1)
    out = {
        "runs": n_runs,
        "steps_per_run": steps,
        "threads": pendulum.simulation.available_threads(),
        "simulate_batch_s": ours,
        "simulate_batch_runs_per_s": n_runs / ours,
        "numpy_rk4_s": baseline,
        "numpy_rk4_runs_per_s": n_runs / baseline,
        "library_numpy_fallback_s": fallback,
        "speedup_vs_numpy_rk4": baseline / ours,
        "speedup_vs_library_numpy_fallback": fallback / ours,
        "max_abs_diff_vs_numpy_rk4": float(np.abs(result.final[finite] - final.T[finite]).max()),
        "status_counts": result.counts(),
    }
    print(
        f"batch, {n_runs} runs x 10 s at dt=1e-3: simulate_batch {ours:.2f} s "
        f"({out['simulate_batch_runs_per_s']:.0f} runs/s); numpy RK4 {baseline:.2f} s "
        f"({out['numpy_rk4_runs_per_s']:.0f} runs/s) -> {out['speedup_vs_numpy_rk4']:.2f}x; "
        f"library numpy fallback {fallback:.2f} s; statuses {out['status_counts']}"
    )
    return out


def first_call() -> dict:
    with tempfile.TemporaryDirectory() as cache:
        previous = os.environ.get("PENDULUM_CACHE_DIR")
        os.environ["PENDULUM_CACHE_DIR"] = cache
        try:
            for cached in (compiled._graph, compiled._source, compiled._step):
                cached.cache_clear()  # as in a fresh process: the graph and its C code are built anew
            compiler = pendulum.simulation.find_compiler()
            start = time.perf_counter()
            name, source = pendulum.simulation.rk4_source(
                closed_loop_of(pendulum.Unified()), 10_000, 1, pendulum.Params().vector()
            )
            codegen = time.perf_counter() - start
            start = time.perf_counter()
            compiled_library(name, source, compiler)
            compile_seconds = time.perf_counter() - start
            start = time.perf_counter()
            pendulum.simulation.load_function(name, source, compiler)
            load = time.perf_counter() - start
            x0 = np.array([[0.01, 0.5, 0, 0], [0.01, -0.5, 0, 0]])
            start = time.perf_counter()
            pendulum.simulate_batch(x0, 10.0, method="rk4", dt=1e-3)
            cached = time.perf_counter() - start
        finally:
            if previous is None:
                del os.environ["PENDULUM_CACHE_DIR"]
            else:
                os.environ["PENDULUM_CACHE_DIR"] = previous
    out = {
        "codegen_s": codegen,
        "compile_s": compile_seconds,
        "load_s": load,
        "c_source_bytes": len(source),
        "cached_call_2_runs_s": cached,
        "compiler": compiler,
    }
    print(
        f"first call of simulate_batch: C code generation {codegen * 1e3:.0f} ms, "
        f"compilation {compile_seconds:.2f} s, loading {load * 1e3:.1f} ms; "
        f"a later call (library cached) for 2 runs: {cached * 1e3:.1f} ms"
    )
    return out


def run() -> dict:
    from bench.floors import check

    result = {
        "batch": batch_runs(),
        "first_call": first_call(),
        "load_average": os.getloadavg()[0],
    }
    result["floor_checks"] = [
        check("simulate.batch_vs_numpy_rk4", result["batch"]["speedup_vs_numpy_rk4"], FLOOR_VS_NUMPY_RK4),
    ]
    return result


if __name__ == "__main__":
    run()
