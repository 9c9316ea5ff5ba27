"""Batch of runs: ``pendulum.simulate_batch`` (adaptive and RK4) against a numba ``prange`` RK4, same threads.

Run with ``python -m bench batch`` (part of ``make bench``).

10,000 runs of 10 s from ``x0 = [0.01, theta, 0, 0]``, ``theta`` =
``linspace(-pi, pi, 10000)``, classical RK4 at dt = 1e-3, final states only;
each side with 2 threads (the headline, checked against
``FLOORS["batch.vs_numba_prange_2_threads"]``) and with 1 thread (so that
the ratio per thread shows whether one side scales better).  Both use the
same scheme and step, so they are at equal accuracy by construction; that
accuracy is measured on an evenly spaced subset of ``SUBSET`` runs against
DOP853 at rtol = atol = 1e-12 (:func:`bench.reference.final_states`, kept
in memory; runs whose reference runs away are left out and counted).

The default contender (``simulate_batch(x0, T_FINAL)``, the method and tolerances a user gets without
options) must meet the same accuracy bar and the floor ``batch.default_vs_numba_prange_2_threads``.

The adaptive contender (``simulate_batch(method=ADAPTIVE)``) runs at the loosest
of :data:`ADAPTIVE_TOLERANCES` whose final states meet the accuracy bar on the
subset (median error <= 1e-6, 99th percentile <= 1e-4 vs DOP853, as the
issue asks); its ratio over the numba RK4 at dt = 1e-3 with 2 threads is the
floor ``batch.adaptive_vs_numba_prange_2_threads`` (that RK4 itself misses
the 99th-percentile bar).

Timing: equal repetitions, interleaved, best and median
(:func:`bench.timing.interleaved`); the first call (numba compilation, or
loading the library's compiled C from its disk cache) is timed on 4 runs and
reported apart.
"""

from __future__ import annotations

import math
import time

import numpy as np

import pendulum
from bench import floors, reference, timing
from bench.peers import numba_peer

__all__ = ["DT", "N_RUNS", "REPEATS", "SUBSET", "THREADS", "T_FINAL", "errors", "initial_states", "run"]

N_RUNS = 10_000
T_FINAL = 10.0
DT = 1e-3
#: Runs of the accuracy subset (DOP853 at 1e-12 takes ~0.15 s per run).
SUBSET = 200
#: Steady-state calls per contender.
REPEATS = 4
#: Thread counts measured, the first one the headline.
THREADS = (2, 1)
#: The adaptive method of the batch (DOP853 switching to BDF where a run is stiff: the upright tails), and
#: the tolerances tried (rtol = atol), loosest first.
ADAPTIVE = "auto"
ADAPTIVE_TOLERANCES = (1e-6, 5e-7, 2e-7, 1e-7, 5e-8, 2e-8, 1e-8)
#: The accuracy bar of the adaptive contender on the subset.
MEDIAN_BAR, P99_BAR = 1e-6, 1e-4


def initial_states(n: int = N_RUNS) -> np.ndarray:
    """``(n, 4)`` initial states ``[0.01, theta, 0, 0]`` with ``theta = linspace(-pi, pi, n)``."""
    x0 = np.zeros((n, 4))
    x0[:, 0], x0[:, 1] = 0.01, np.linspace(-math.pi, math.pi, n)
    return x0


def errors(final: np.ndarray, ref: np.ndarray) -> dict:
    """Error statistics of final states against reference ones, over runs whose reference is finite.

    Parameters
    ----------
    final, ref : numpy.ndarray, shape (B, 4)
        Final states and their references (NaN rows: no reference).

    Returns
    -------
    dict
        ``runs_compared``; per-run max |error| over the 4 states: ``median``, ``p99``, ``max``;
        ``non_finite``: runs not finite here although their reference is.
    """
    has_ref = np.isfinite(ref).all(axis=1)
    finite = np.isfinite(final).all(axis=1)
    per_run = np.abs(final[has_ref & finite] - ref[has_ref & finite]).max(axis=1)
    stats = (
        {"median": float(np.median(per_run)), "p99": float(np.percentile(per_run, 99)), "max": float(per_run.max())}
        if per_run.size
        else {"median": None, "p99": None, "max": None}
    )
    return {"runs_compared": int(per_run.size), **stats, "non_finite": int((has_ref & ~finite).sum())}


def run() -> dict:
    """Measure, print and return the results for ``bench/results.json``."""
    x0 = initial_states()
    subset = np.linspace(0, N_RUNS - 1, SUBSET).round().astype(int)
    start = time.perf_counter()
    ref = reference.final_states(x0[subset], T_FINAL)
    reference_s = time.perf_counter() - start
    no_reference = int((~np.isfinite(ref).all(axis=1)).sum())
    threads = list(THREADS)
    tolerance, trials = None, []
    for tol in ADAPTIVE_TOLERANCES:  # the loosest tolerance that meets the bar, found on the subset
        final = pendulum.simulate_batch(x0[subset], T_FINAL, method=ADAPTIVE, rtol=tol, atol=tol).final
        e = errors(final, ref)
        trials.append({"rtol": tol, **e})
        if e["median"] <= MEDIAN_BAR and e["p99"] <= P99_BAR:
            tolerance = tol
            break
    contenders, first_calls = {}, {}
    if tolerance is not None:
        for n in threads:
            contenders[(ADAPTIVE, n)] = lambda n=n: (
                pendulum.simulate_batch(x0, T_FINAL, method=ADAPTIVE, rtol=tolerance, atol=tolerance, threads=n).final
            )
            first_calls[(ADAPTIVE, n)] = lambda n=n: (
                pendulum.simulate_batch(
                    x0[:4], T_FINAL, method=ADAPTIVE, rtol=tolerance, atol=tolerance, threads=n
                ).final
            )
    for n in threads:
        contenders[("pendulum", n)] = lambda n=n: (
            pendulum.simulate_batch(x0, T_FINAL, method="rk4", dt=DT, threads=n).final
        )
        first_calls[("pendulum", n)] = lambda n=n: (
            pendulum.simulate_batch(x0[:4], T_FINAL, method="rk4", dt=DT, threads=n).final
        )
    # The path a user gets by default: no method, no tolerances (only the thread count of the comparison).
    for n in threads:
        contenders[("default", n)] = lambda n=n: pendulum.simulate_batch(x0, T_FINAL, threads=n).final
        first_calls[("default", n)] = lambda n=n: pendulum.simulate_batch(x0[:4], T_FINAL, threads=n).final
    missing = numba_peer.available()
    if missing is None:
        for n in threads:
            contenders[("numba", n)] = lambda n=n: numba_peer.batch_final(x0, T_FINAL, DT, threads=n)
            first_calls[("numba", n)] = lambda n=n: numba_peer.batch_final(x0[:4], T_FINAL, DT, threads=n)
    timings, results = timing.interleaved(contenders, REPEATS, first_calls=first_calls)

    sides = {}
    for (side, n), result in results.items():
        if isinstance(result, Exception):
            sides[f"{side}_{n}_threads"] = {"failed": f"{type(result).__name__}: {result}"}
            continue
        t = timings[(side, n)]
        sides[f"{side}_{n}_threads"] = {
            **t.as_dict(),
            "threads": n,
            "runs_per_s": N_RUNS / t.best,
            "runs_per_s_per_thread": N_RUNS / t.best / n,
            "errors_vs_dop853": errors(result[subset], ref),
            "non_finite_runs": int((~np.isfinite(result).all(axis=1)).sum()),
        }
    speedup, adaptive_speedup, default_speedup = {}, {}, {}
    for n in threads:
        peer = sides.get(f"numba_{n}_threads", {})
        for table, mine in (
            (speedup, f"pendulum_{n}_threads"),
            (adaptive_speedup, f"{ADAPTIVE}_{n}_threads"),
            (default_speedup, f"default_{n}_threads"),
        ):
            ours = sides.get(mine, {})
            if "best_s" in ours and "best_s" in peer:
                table[f"{n}_threads"] = {
                    "best": peer["best_s"] / ours["best_s"],
                    "median": peer["median_s"] / ours["median_s"],
                    "per_thread_runs_ratio": ours["runs_per_s_per_thread"] / peer["runs_per_s_per_thread"],
                }
    headline = adaptive_speedup.get(f"{threads[0]}_threads", {}).get("best")
    if tolerance is None:
        headline = 0.0  # no tolerance met the accuracy bar: that fails the floor
    default = sides.get(f"default_{threads[0]}_threads", {})
    default_errors = default.get("errors_vs_dop853", {})
    default_accurate = (
        default_errors.get("median") is not None
        and default_errors["median"] <= MEDIAN_BAR
        and default_errors["p99"] <= P99_BAR
    )
    default_headline = default_speedup.get(f"{threads[0]}_threads", {}).get("best") if default_accurate else 0.0
    skipped = f"numba not run: {missing}" if missing else None

    print(
        f"{N_RUNS:,} runs x {T_FINAL:g} s, RK4 at dt = {DT:g}, final states; {REPEATS} interleaved repeats; "
        f"accuracy on {SUBSET} runs vs DOP853 at 1e-12 ({reference_s:.1f} s; {no_reference} run away, left out)"
    )
    for name, side in sides.items():
        if "failed" in side:
            print(f"  {name:<20} failed: {side['failed']}")
            continue
        e = side["errors_vs_dop853"]
        print(
            f"  {name:<20} best {side['best_s']:6.2f} s  median {side['median_s']:6.2f} s  "
            f"({side['runs_per_s']:6.0f} runs/s, {side['runs_per_s_per_thread']:6.0f} per thread)  "
            f"first call (4 runs) {side['first_call_s'] * 1e3:7.1f} ms   error median {e['median']:.1e}, "
            f"p99 {e['p99']:.1e} ({e['runs_compared']} runs; {e['non_finite']} non-finite)"
        )
    if missing:
        print(f"  numba: not run: {missing}")
    print(f"  adaptive ({ADAPTIVE}) tolerance meeting median <= {MEDIAN_BAR:g}, p99 <= {P99_BAR:g}: {tolerance}")
    print(f"  the default (simulate_batch(x0, t_final)) meets the accuracy bar: {default_accurate}")
    for label, table in (("RK4", speedup), (ADAPTIVE, adaptive_speedup), ("default", default_speedup)):
        for key, value in table.items():
            print(
                f"  speedup of simulate_batch {label} over numba prange RK4, {key.replace('_', ' ')}: "
                f"{value['best']:.2f}x (from medians {value['median']:.2f}x)"
            )
    return {
        "runs": N_RUNS,
        "t_final": T_FINAL,
        "dt": DT,
        "repeats": REPEATS,
        "reference": {
            "method": "scipy DOP853",
            "rtol": reference.RTOL,
            "atol": reference.ATOL,
            "subset": SUBSET,
            "build_s": reference_s,
            "runs_without_reference": no_reference,
        },
        "sides": sides,
        "numba_unavailable": missing,
        "speedup_vs_numba_prange": speedup,
        "adaptive": {"method": ADAPTIVE, "rtol_atol": tolerance, "trials": trials},
        "adaptive_speedup_vs_numba_prange": adaptive_speedup,
        "default": {"method": pendulum.simulation.default_method(warn=False).name, "accurate": default_accurate},
        "default_speedup_vs_numba_prange": default_speedup,
        "floor_checks": [
            floors.check("batch.adaptive_vs_numba_prange_2_threads", headline, skipped=skipped),
            floors.check("batch.default_vs_numba_prange_2_threads", default_headline, skipped=skipped),
        ],
    }


if __name__ == "__main__":
    run()
