"""Batch of the double pendulum on a cart under LQR: ``pendulum.simulate_batch`` against a numba ``prange`` RK4.

Run with ``python -m bench double_cartpole`` (part of ``make bench``).

The plant is ``pendulum.plant("double_cartpole")`` with its default parameters, balanced by
``pendulum.LQR(params=..., Q=Q, R=R)``, ``u = -K state``; the peer is
:mod:`bench.peers.double_cartpole_numba`, the same equations derived and written independently, with
the same ``K``.  Its right-hand side is checked against the plant's ``dynamics_function`` at
:data:`RHS_CHECKS` random states before anything is timed (relative difference <= 1e-12, else the
benchmark fails).

10,000 runs of 10 s from random starts near upright (seeded; ``x, theta1, theta2`` uniform in
+-:data:`SPREAD`, velocities 0), final states only, each side with 2 threads (the headline) and 1.
The runs settle: their final states are ~1e-5 (the slowest closed-loop pole is -1.18 /s), so an error
bar in absolute terms must be read against that.  Accuracy is the max-norm of the final-state error
of each run against DOP853 at rtol = atol = 1e-12 (:func:`bench.reference.final_states` on the peer's
plain-Python right-hand side) on an evenly spaced subset of :data:`SUBSET` runs; that reference is
within ~4e-11 (99th percentile) of DOP853 at 1e-14, so errors below ~1e-10 are not resolved.  Two
bars (:data:`BARS`), each a median and a 99th percentile over the subset:

- ``"tight"``: median <= 1e-9, p99 <= 1e-8, i.e. ~1e-4 of the final states; the headline.
- ``"loose"``: median <= 1e-6, p99 <= 1e-4, the cart-pole batch benchmark's bar (``bench/batch.py``),
  which here allows ~10 % error in a final state.

For each bar the numba RK4 runs at the largest step of :data:`DT_CANDIDATES` that meets it, and
``simulate_batch(method="auto")`` at the loosest tolerance (rtol = atol) of :data:`TOLERANCES` that
meets it; both choices are made on the subset, and every trial is kept.  The default path a user
gets (``simulate_batch(x0, 10.0, params=..., controller=lqr)``, no options but the threads) is timed
too, and compared with the numba RK4 of the tightest bar it meets.  ``simulate_batch(method="rk4")``
at the tight bar's step is the same scheme and step as the peer, so its ratio compares the two
implementations alone.  No floor: the issue states none for this comparison, so the ratios are
reported, not checked.

Timing: equal repetitions, interleaved, best and median (:func:`bench.timing.interleaved`).  First
calls are measured apart, each in a new interpreter on 4 runs: numba's compilation of the kernel,
the library's RK4, and its default path with the compiled C loaded from the disk cache and compiled
into an empty one.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import pendulum
from bench import reference, timing
from bench.peers import double_cartpole_numba as peer

__all__ = [
    "BARS",
    "DT_CANDIDATES",
    "N_RUNS",
    "REPEATS",
    "SPREAD",
    "SUBSET",
    "THREADS",
    "TOLERANCES",
    "T_FINAL",
    "Q",
    "R",
    "check_rhs",
    "errors",
    "initial_states",
    "run",
]

N_RUNS = 10_000
T_FINAL = 10.0
#: Half-width of the uniform starts of ``x`` (m), ``theta1`` and ``theta2`` (rad); velocities start at 0.
SPREAD = 0.1
SEED = 19
#: The LQR weights (the plant's documented example).
Q, R = (1, 10, 10, 1, 1, 1), 0.1
#: Runs of the accuracy subset (DOP853 at 1e-12 takes ~10 ms per run).
SUBSET = 200
#: Steady-state calls per contender.
REPEATS = 5
#: Thread counts measured, the first one the headline.
THREADS = (2, 1)
#: Accuracy bars on the subset, ``(median, p99)`` of the per-run max |final-state error|; the first is the headline.
BARS = {"tight": (1e-9, 1e-8), "loose": (1e-6, 1e-4)}
#: RK4 steps tried for the numba peer, s, largest first (RK4's stability limit here is ~0.17 s).
DT_CANDIDATES = (0.1, 0.08, 0.0625, 0.05, 0.04, 0.03125, 0.025, 0.02, 0.016, 0.0125, 0.01, 0.005, 0.002, 0.001)
#: The library's adaptive method and the tolerances tried (rtol = atol), loosest first.
ADAPTIVE = "auto"
TOLERANCES = (1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6, 5e-7, 2e-7, 1e-7, 5e-8, 2e-8, 1e-8, 5e-9, 2e-9, 1e-9, 5e-10)
#: Random states of the right-hand-side check, and the largest relative difference accepted.
RHS_CHECKS, RHS_AGREEMENT = 1000, 1e-12
#: A run counts as settled when every |final state| is at most this (the starts are ~0.1).
SETTLED = 1e-3


def initial_states(n: int = N_RUNS, seed: int = SEED) -> np.ndarray:
    """``(n, 6)`` starts: ``x, theta1, theta2`` uniform in +-:data:`SPREAD`, velocities 0."""
    x0 = np.zeros((n, 6))
    x0[:, :3] = np.random.default_rng(seed).uniform(-SPREAD, SPREAD, (n, 3))
    return x0


def errors(final: np.ndarray, ref: np.ndarray) -> dict:
    """Error statistics of final states against reference ones, over runs whose reference is finite.

    Parameters
    ----------
    final, ref : numpy.ndarray, shape (B, 6)
        Final states and their references (NaN rows: no reference).

    Returns
    -------
    dict
        ``runs_compared``; per-run max |error| over the 6 states: ``median``, ``p99``, ``max``;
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


def _meets(e: dict, bar: tuple[float, float]) -> bool:
    return e["median"] is not None and e["non_finite"] == 0 and e["median"] <= bar[0] and e["p99"] <= bar[1]


def check_rhs(plant, params, K, n: int = RHS_CHECKS, seed: int = 7) -> float:
    """Largest relative difference of the peer's right-hand side from ``plant.dynamics_function``.

    At ``n`` random states (``x`` in +-1 m, angles in +-pi, rates in +-5), force ``-K state``; the
    peer's plain-Python :func:`~bench.peers.double_cartpole_numba.closed_loop` and, if numba imports,
    its jit-compiled form.  Relative to ``max(1, max |state_dot|)``.

    Raises
    ------
    RuntimeError
        If the difference exceeds :data:`RHS_AGREEMENT`: the peer solves other equations.
    """
    K = np.asarray(K, dtype=float).ravel()
    k, p = tuple(K), tuple(float(v) for v in params.vector())
    f, vector = plant.dynamics_function, params.vector()
    forms = [peer.closed_loop] + ([peer.compiled()[0]] if peer.available() is None else [])
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        state = rng.uniform(-1, 1, 6) * np.array([1.0, np.pi, np.pi, 5.0, 5.0, 5.0])
        want = np.asarray(f(state, -K @ state, vector)).ravel()
        scale = max(1.0, float(np.abs(want).max()))
        for form in forms:
            got = np.asarray(form(tuple(state.tolist()), k, p))
            worst = max(worst, float(np.abs(got - want).max()) / scale)
    if not worst <= RHS_AGREEMENT:
        raise RuntimeError(
            f"the numba peer's right-hand side differs from pendulum.plant('double_cartpole').dynamics_function "
            f"by {worst:.2g} (relative) at a random state; fix bench/peers/double_cartpole_numba.py"
        )
    return worst


FIRST_CALL = """
import time
import numpy as np
import pendulum
from bench.double_cartpole import Q, R, initial_states
double = pendulum.plant("double_cartpole")
params = double.Params()
lqr = pendulum.LQR(params=params, Q=Q, R=R)
x0 = initial_states(4)
start = time.perf_counter()
{call}
print(time.perf_counter() - start)
"""
FIRST_CALLS = {
    "pendulum_default": "pendulum.simulate_batch(x0, 10.0, params=params, controller=lqr, threads=2)",
    "pendulum_rk4": (
        "pendulum.simulate_batch(x0, 10.0, params=params, controller=lqr, method='rk4', dt=0.02, threads=2)"
    ),
    "numba": (
        "from bench.peers import double_cartpole_numba as peer\n"
        "names = [p.name for p in double.parameters]\n"
        "peer.batch_final(x0, 10.0, 0.02, lqr.K, dict(zip(names, params.vector())), threads=2)"
    ),
}


def _first_call(call: str, env: dict | None = None) -> float:
    """Seconds of ``call`` (on 4 runs) in a new interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", FIRST_CALL.format(call=call)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=Path(__file__).resolve().parent.parent,
    )
    return float(out.stdout.strip().splitlines()[-1])


def first_calls(numba: bool) -> dict:
    """Seconds of each first call, on 4 runs, in a new interpreter (the library's also into an empty cache)."""
    out = {name: _first_call(call) for name, call in FIRST_CALLS.items() if numba or name != "numba"}
    with tempfile.TemporaryDirectory() as empty:
        env = dict(os.environ, PENDULUM_CACHE_DIR=empty)
        out["pendulum_default_empty_cache"] = _first_call(FIRST_CALLS["pendulum_default"], env)
    return out


def run() -> dict:
    """Measure, print and return the results for ``bench/results.json``."""
    double = pendulum.plant("double_cartpole")
    params = double.Params()
    start = time.perf_counter()
    lqr = pendulum.LQR(params=params, Q=list(Q), R=R)
    lqr_s = time.perf_counter() - start
    K = lqr.K.ravel()
    by_name = dict(zip((p.name for p in double.parameters), params.vector().tolist(), strict=True))
    missing = peer.available()
    rhs_difference = check_rhs(double, params, K)
    first = first_calls(numba=missing is None)

    x0 = initial_states()
    subset = np.linspace(0, N_RUNS - 1, SUBSET).round().astype(int)
    start = time.perf_counter()
    ref = reference.final_states(x0[subset], T_FINAL, rhs=peer.scipy_rhs(K, by_name))
    reference_s = time.perf_counter() - start
    no_reference = int((~np.isfinite(ref).all(axis=1)).sum())

    def batch(rows, **options):
        return pendulum.simulate_batch(rows, T_FINAL, params=params, controller=lqr, **options)

    # The settings of each bar, found on the subset: the numba step, then the library's tolerance.
    dt_trials, tol_trials = [], []
    if missing is None:
        for dt in DT_CANDIDATES:
            dt_trials.append({"dt": dt, **errors(peer.batch_final(x0[subset], T_FINAL, dt, K, by_name), ref)})
    for tol in TOLERANCES:
        result = batch(x0[subset], method=ADAPTIVE, rtol=tol, atol=tol)
        e = errors(result.final, ref)
        tol_trials.append({"rtol": tol, **e, "nfevals_mean": float(result.info["nfevals"].mean())})
    default = batch(x0[subset])  # the path a user gets: no method, no tolerances
    default_errors = errors(default.final, ref)
    default_setting = f"no options ({default.method}, rtol = {default.info['rtol']:g}, atol = {default.info['atol']:g})"
    chosen = {}
    for bar_name, bar in BARS.items():
        dt = next((t["dt"] for t in dt_trials if _meets(t, bar)), None)
        tol = next((t["rtol"] for t in tol_trials if _meets(t, bar)), None)
        chosen[bar_name] = {"median_bar": bar[0], "p99_bar": bar[1], "numba_dt": dt, "rtol_atol": tol}
    default_bar = next((name for name, bar in BARS.items() if _meets(default_errors, bar)), None)

    threads = list(THREADS)
    same_step = chosen[next(iter(BARS))]["numba_dt"] or DT_CANDIDATES[-1]
    # side -> (the bar it was chosen for, its setting, evaluations of the right-hand side per run if fixed)
    described = {
        "default": (default_bar, default_setting, None),
        "rk4": (next(iter(BARS)), f"method='rk4', dt = {same_step:g}", 4 * peer.steps(T_FINAL, same_step)),
    }
    contenders = {}
    for n in threads:
        contenders[("default", n)] = lambda n=n: batch(x0, threads=n)
    for bar_name, settings in chosen.items():
        tol, dt = settings["rtol_atol"], settings["numba_dt"]
        if tol is not None:
            described[f"{ADAPTIVE}_{bar_name}"] = (bar_name, f"method='{ADAPTIVE}', rtol = atol = {tol:g}", None)
        if dt is not None:
            described[f"numba_{bar_name}"] = (bar_name, f"RK4, dt = {dt:g}", 4 * peer.steps(T_FINAL, dt))
        for n in threads:
            if tol is not None:
                contenders[(f"{ADAPTIVE}_{bar_name}", n)] = lambda n=n, tol=tol: batch(
                    x0, method=ADAPTIVE, rtol=tol, atol=tol, threads=n
                )
            if dt is not None:
                contenders[(f"numba_{bar_name}", n)] = lambda n=n, dt=dt: peer.batch_final(
                    x0, T_FINAL, dt, K, by_name, threads=n
                )
    for n in threads:
        contenders[("rk4", n)] = lambda n=n: batch(x0, method="rk4", dt=same_step, threads=n)
    stand_ins = {key: (lambda: None) for key in contenders}  # first calls are measured apart, in new interpreters
    timings, results = timing.interleaved(contenders, REPEATS, first_calls=stand_ins)

    sides = {}
    for (side, n), result in results.items():
        name = f"{side}_{n}_threads"
        if isinstance(result, Exception):
            sides[name] = {"failed": f"{type(result).__name__}: {result}"}
            continue
        final = result if isinstance(result, np.ndarray) else result.final
        t = timings[(side, n)].as_dict()
        del t["first_call_s"]  # a stand-in's: see first_calls
        bar_name, setting, evaluations = described[side]
        sides[name] = {
            **t,
            "contender": side,
            "bar": bar_name,
            "setting": setting,
            "threads": n,
            "runs_per_s": N_RUNS / t["best_s"],
            "runs_per_s_per_thread": N_RUNS / t["best_s"] / n,
            "errors_vs_dop853": errors(final[subset], ref),
            "settled_runs": int((np.abs(final) <= SETTLED).all(axis=1).sum()),
            "non_finite_runs": int((~np.isfinite(final).all(axis=1)).sum()),
            "rhs_evaluations_per_run": evaluations,
        }
        if not isinstance(result, np.ndarray):
            sides[name]["status_counts"] = {k: v for k, v in result.counts().items() if v}
            if "nfevals" in result.info:
                sides[name]["rhs_evaluations_per_run"] = float(result.info["nfevals"].mean())

    def ratio(ours: str, theirs: str, n: int) -> dict | None:
        a, b = sides.get(f"{ours}_{n}_threads", {}), sides.get(f"{theirs}_{n}_threads", {})
        if "best_s" not in a or "best_s" not in b:
            return None
        return {"best": b["best_s"] / a["best_s"], "median": b["median_s"] / a["median_s"]}

    speedups = {}
    for bar_name in BARS:
        speedups[f"{ADAPTIVE}_vs_numba_{bar_name}"] = {
            f"{n}_threads": ratio(f"{ADAPTIVE}_{bar_name}", f"numba_{bar_name}", n) for n in threads
        }
    if default_bar is not None:
        speedups[f"default_vs_numba_{default_bar}"] = {
            f"{n}_threads": ratio("default", f"numba_{default_bar}", n) for n in threads
        }
    tight = next(iter(BARS))
    if chosen[tight]["numba_dt"] is not None:
        speedups["rk4_vs_numba_same_step"] = {f"{n}_threads": ratio("rk4", f"numba_{tight}", n) for n in threads}
    headline = (speedups[f"{ADAPTIVE}_vs_numba_{tight}"].get(f"{threads[0]}_threads") or {}).get("best")

    print(
        f"{N_RUNS:,} runs x {T_FINAL:g} s of the double cart-pole under LQR, starts uniform in +-{SPREAD:g} "
        f"(x, theta1, theta2); {REPEATS} interleaved repeats; accuracy on {SUBSET} runs vs DOP853 at 1e-12 "
        f"({reference_s:.1f} s; {no_reference} without reference); peer RHS within {rhs_difference:.1g} of the plant's"
    )
    for bar_name, settings in chosen.items():
        print(
            f"  bar {bar_name} (median <= {settings['median_bar']:g}, p99 <= {settings['p99_bar']:g}): "
            f"numba RK4 dt = {settings['numba_dt']}, {ADAPTIVE} rtol = atol = {settings['rtol_atol']}"
        )
    print(
        f"  default path: error median {default_errors['median']:.1e}, p99 {default_errors['p99']:.1e}; "
        f"meets bar: {default_bar}"
    )
    for name, side in sides.items():
        if "failed" in side:
            print(f"  {name:<22} failed: {side['failed']}")
            continue
        e = side["errors_vs_dop853"]
        print(
            f"  {name:<22} best {side['best_s']:6.3f} s  median {side['median_s']:6.3f} s  "
            f"({side['runs_per_s']:8.0f} runs/s, {side['runs_per_s_per_thread']:8.0f} per thread)  "
            f"error median {e['median']:.1e}, p99 {e['p99']:.1e}; "
            f"{side['rhs_evaluations_per_run']:.0f} RHS evaluations per run; settled {side['settled_runs']}; "
            f"{side['setting']}"
        )
    for label, seconds in first.items():
        print(f"  first call (4 runs, new interpreter) {label}: {seconds * 1e3:.1f} ms")
    for label, table in speedups.items():
        for key, value in table.items():
            if value is not None:
                print(f"  {label}, {key.replace('_', ' ')}: {value['best']:.2f}x (from medians {value['median']:.2f}x)")
    return {
        "runs": N_RUNS,
        "t_final": T_FINAL,
        "spread": SPREAD,
        "seed": SEED,
        "lqr": {"Q": list(Q), "R": R, "K": K.tolist(), "build_s": lqr_s},
        "repeats": REPEATS,
        "peer_rhs_max_relative_difference": rhs_difference,
        "reference": {
            "method": "scipy DOP853",
            "rtol": reference.RTOL,
            "atol": reference.ATOL,
            "subset": SUBSET,
            "build_s": reference_s,
            "runs_without_reference": no_reference,
        },
        "bars": chosen,
        "dt_trials": dt_trials,
        "tolerance_trials": tol_trials,
        "default": {
            "method": default.method,
            "setting": default_setting,
            "errors_vs_dop853": default_errors,
            "meets_bar": default_bar,
        },
        "first_calls_s": first,
        "sides": sides,
        "numba_unavailable": missing,
        "speedups_vs_numba_prange": speedups,
        "headline": {
            "what": f"numba prange RK4 time / simulate_batch {ADAPTIVE} time, {threads[0]} threads, bar {tight}",
            "ratio": headline,
        },
    }


if __name__ == "__main__":
    run()
