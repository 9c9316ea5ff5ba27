"""Optimal control: the optimal swing-up's solve time and the NMPC's compute time per sample (issue 20, item 8).

Run with ``python -m bench optimal`` (part of ``make bench``), or ``python -m bench.optimal`` to print the
results without writing bench/results.json.

(a) ``pendulum.optimal.swing_up(u_max=20, x_max=0.5)`` at its default transcription and intervals (Radau,
100): the paper's cart-pole from hanging to upright at rest in least time.  The first call of the process
(CasADi's ``Opti`` and IPOPT set up for the first time) is reported apart from :data:`REPEATS` repeated
calls (best and median wall time, IPOPT's own ``solve_s`` and iterations).

(b) :class:`pendulum.MPC` at its defaults in a 50 Hz sampled-data loop (``pendulum.simulate(...,
sample_time=0.02)``) swinging the same plant up from hanging, ``u_max = 20`` N, ``x_max = 0.5`` m, over
:data:`T_FINAL` s, :data:`REPEATS` runs, each with a new controller; the same for IPOPT
(``solver="ipopt"``) for comparison.  The wall time of every call of ``sample`` is the controller's
``log[k]["solve_s"]``: the first sample of each run (it includes the swing-up guess, a Radau swing-up of
20 intervals) is reported apart; the others are pooled over the runs for the median, the 99th percentile
and the maximum.  "keeps up" means a 99th percentile below the 20 ms sample time.  The time to construct
each controller is reported too (the first one may include compiling the NLP's C, ~5 s, once per machine).

The machine's load average when the timing starts and ends is part of the result: the per-sample times
are wall times, and another process on the same cores lengthens them.
"""

from __future__ import annotations

import os
import time

import numpy as np

import pendulum
from pendulum.optimal import swing_up

__all__ = ["REPEATS", "SAMPLE_TIME", "T_FINAL", "run"]

#: Repetitions of each measurement (equal for every contender).
REPEATS = 3
#: The MPC's sample time, s (50 Hz), and each closed-loop run's length, s.
SAMPLE_TIME, T_FINAL = 0.02, 5.0
U_MAX, X_MAX = 20.0, 0.5
HANGING = [0.0, np.pi, 0.0, 0.0]


def _load() -> list[float] | None:
    return [round(value, 2) for value in os.getloadavg()] if hasattr(os, "getloadavg") else None


def swing_up_times() -> dict:
    """(a): the first call apart, then :data:`REPEATS` calls."""

    def call() -> tuple[float, dict, float]:
        start = time.perf_counter()
        best = swing_up(u_max=U_MAX, x_max=X_MAX)
        return time.perf_counter() - start, best.report, best.t_final

    first_s, first_report, t_final = call()
    repeated = [call() for _ in range(REPEATS)]
    walls = [wall for wall, _, _ in repeated]
    return {
        "intervals": 100,
        "transcription": "radau",
        "t_final": t_final,
        "iterations": first_report["iterations"],
        "status": first_report["status"],
        "first_call_s": first_s,
        "best_s": min(walls),
        "median_s": float(np.median(walls)),
        "ipopt_solve_s_median": float(np.median([report["solve_s"] for _, report, _ in repeated])),
        "repeats": REPEATS,
    }


def mpc_times(solver: str | None) -> dict:
    """(b) for one solver (None: the default): :data:`REPEATS` closed-loop runs, each with a new MPC."""
    options = {} if solver is None else {"solver": solver}
    first, rest, iterations, builds, statuses, failures = [], [], [], [], [], 0
    for _ in range(REPEATS):
        start = time.perf_counter()
        mpc = pendulum.MPC(u_max=U_MAX, x_max=X_MAX, **options)
        builds.append(time.perf_counter() - start)
        run = pendulum.simulate(
            HANGING, T_FINAL, controller=mpc, sample_time=SAMPLE_TIME, u_max=U_MAX, x_max=X_MAX
        )  # fmt: skip
        times = [entry["solve_s"] for entry in mpc.log]
        first.append(times[0])
        rest.extend(times[1:])
        iterations.extend(entry["iterations"] or 0 for entry in mpc.log[1:])
        statuses.append(run.status)
        failures += mpc.failures
    rest_ms = np.array(rest) * 1e3
    return {
        "solver": mpc.solver,
        "compiled": mpc.compiled,
        "horizon": mpc.horizon,
        "intervals": mpc.intervals,
        "substeps": mpc.substeps,
        "statuses": statuses,
        "failures": failures,
        "construct_s": builds,
        "first_sample_s": first,
        "samples": len(rest),
        "median_ms": float(np.median(rest_ms)),
        "p99_ms": float(np.percentile(rest_ms, 99)),
        "max_ms": float(rest_ms.max()),
        "iterations_median": float(np.median(iterations)),
        "iterations_max": int(max(iterations)),
        "keeps_up": bool(np.percentile(rest_ms, 99) < SAMPLE_TIME * 1e3),
    }


def run() -> dict:
    """Measure, print and return the results for ``bench/results.json``."""
    load_before = _load()
    up = swing_up_times()
    print(
        f"swing_up(u_max=20, x_max=0.5), radau, 100 intervals: t_final = {up['t_final']:.4f} s, "
        f"{up['iterations']} IPOPT iterations; first call {up['first_call_s']:.2f} s, then best "
        f"{up['best_s']:.2f} s, median {up['median_s']:.2f} s (IPOPT {up['ipopt_solve_s_median']:.2f} s)",
        flush=True,
    )
    mpc = {}
    for label, solver in (("default", None), ("ipopt", "ipopt")):
        row = mpc_times(solver)
        mpc[label] = row
        print(
            f"MPC {label} ({row['solver']}, compiled={row['compiled']}, {row['intervals']} intervals over "
            f"{row['horizon']:g} s) at 50 Hz from hanging, {REPEATS} runs of {T_FINAL:g} s: "
            f"{', '.join(row['statuses'])}, {row['failures']} failures; per sample median {row['median_ms']:.1f} ms, "
            f"p99 {row['p99_ms']:.1f} ms, max {row['max_ms']:.1f} ms ({row['samples']} samples; iterations median "
            f"{row['iterations_median']:g}, max {row['iterations_max']}); first sample "
            f"{', '.join(f'{s:.2f}' for s in row['first_sample_s'])} s; construct "
            f"{', '.join(f'{s:.2f}' for s in row['construct_s'])} s; keeps up with 50 Hz: {row['keeps_up']}",
            flush=True,
        )
    load_after = _load()
    print(f"load average (1, 5, 15 min) before {load_before}, after {load_after}")
    return {"swing_up": up, "mpc": mpc, "load_average": {"before": load_before, "after": load_after}}


if __name__ == "__main__":
    run()
