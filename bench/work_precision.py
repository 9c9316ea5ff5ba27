"""Work-precision diagram of case 1: error against a DOP853 reference vs time, for ours and the peers.

Run with ``python -m bench work_precision`` (part of ``make bench``).

Every contender integrates case 1 (x0 = [0.01, pi, 0, 0], 20 s, 2001 evenly
spaced outputs) at several tolerances (adaptive methods, rtol = atol) or
steps (fixed-step RK4).  Its error is the largest absolute difference from
the DOP853 reference (:mod:`bench.reference`, rtol = atol = 1e-12) over all
four states and all output times; the reference's own error is ~3e-9, so
errors below ~1e-8 are not resolved.

Timing (:func:`bench.timing.interleaved`): every (method, setting) pair is a
contender; all get the same ``REPEATS`` calls, interleaved round-robin, and
the best and median are reported; each contender's first call (JIT
compilation, CasADi integrator construction, first-call caches) is timed
and reported apart.  Where a peer is not installed, it is named with the
reason and the rest runs.

From these runs, *time at equal accuracy*: for ``TARGET`` (1e-6 in every
state), each method's fastest run that reaches it, and the speedup of ours
over numbalsoda (its time / ours), checked against
``FLOORS["work_precision.single_run_vs_numbalsoda"]`` (:mod:`bench.floors`).
The diagram is written to ``bench/work_precision.png``.
"""

from __future__ import annotations

import itertools
import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pendulum
from bench import floors, reference, timing
from bench.peers import diffrax_peer, numba_peer, numbalsoda_peer, scipy_peers
from bench.peers._case import CASE1, N_POINTS, T_FINAL
from pendulum._files import save_figure

__all__ = ["FIGURE", "REPEATS", "STEPS", "TARGET", "TOLERANCES", "Method", "equal_accuracy", "figure", "methods", "run"]

#: rtol = atol of the adaptive methods: 1e-5 ... 1e-12 in half decades.
TOLERANCES = tuple(float(f"{10 ** (-k / 2):.3g}") for k in range(10, 25))
#: Largest steps of the fixed-step RK4 methods, s: 4e-3 ... 1.25e-4 in factors of sqrt(2).
STEPS = tuple(float(f"{4e-3 * 2 ** (-k / 2):.3g}") for k in range(11))
#: Steady-state calls per contender (the same for every contender).
REPEATS = 5
#: Accuracy at which the methods' times are compared: max |error| over every state and output time.
TARGET = 1e-6
#: Where :func:`run` saves the diagram.
FIGURE = Path(__file__).resolve().parent / "work_precision.png"


@dataclass(frozen=True)
class Method:
    """One integrator of case 1, run at several settings.

    Attributes
    ----------
    name : str
        Key in the results.
    label : str
        Legend text.
    ours : bool
        True for :mod:`pendulum`'s own methods.
    setting : str
        ``"rtol=atol"`` or ``"dt"``: what ``settings`` holds.
    settings : tuple of float
        The tolerances or steps to run.
    make : callable
        ``make(setting)`` returns a zero-argument callable that runs case 1 and returns its (2001, 4) states.
    unavailable : str or None
        Why the method cannot run here, or None.
    """

    name: str
    label: str
    ours: bool
    setting: str
    settings: tuple[float, ...]
    make: Callable[[float], Callable[[], np.ndarray]]
    unavailable: str | None = None


def _ours_cvodes(tol: float):
    return lambda: pendulum.simulate(CASE1, T_FINAL, method="cvodes", rtol=tol, atol=tol, n_points=N_POINTS).states


def _ours_adaptive(method: str):
    def make(tol: float):
        return lambda: pendulum.simulate(CASE1, T_FINAL, method=method, rtol=tol, atol=tol, n_points=N_POINTS).states

    return make


def _ours_rk4(dt: float):
    return lambda: pendulum.simulate(CASE1, T_FINAL, method="rk4", dt=dt, n_points=N_POINTS).states


def methods() -> list[Method]:
    """Every contender of the diagram, ours first; peers that cannot run carry the reason.

    Returns
    -------
    list of Method
    """
    scipy_missing, nbl_missing = scipy_peers.available(), numbalsoda_peer.available()
    numba_missing, diffrax_missing = numba_peer.available(), diffrax_peer.available()
    return [
        Method(
            "pendulum_auto",
            "pendulum.simulate, auto: DOP853 / BDF (ours)",
            True,
            "rtol=atol",
            TOLERANCES,
            _ours_adaptive("auto"),
        ),
        Method(
            "pendulum_dop853",
            "pendulum.simulate, DOP853 (ours)",
            True,
            "rtol=atol",
            TOLERANCES,
            _ours_adaptive("dop853"),
        ),
        Method(
            "pendulum_dopri5",
            "pendulum.simulate, DOPRI5 (ours)",
            True,
            "rtol=atol",
            TOLERANCES,
            _ours_adaptive("dopri5"),
        ),
        Method("pendulum_cvodes", "pendulum.simulate, CVODES (ours)", True, "rtol=atol", TOLERANCES, _ours_cvodes),
        Method("pendulum_rk4", "pendulum.simulate, RK4 (ours)", True, "dt", STEPS, _ours_rk4),
        Method(
            "numbalsoda",
            "numbalsoda LSODA, numba cfunc RHS",
            False,
            "rtol=atol",
            TOLERANCES,
            lambda tol: lambda: numbalsoda_peer.solve(tol, tol),
            nbl_missing,
        ),
        Method(
            "numba_rk4", "numba @njit RK4", False, "dt", STEPS, lambda dt: lambda: numba_peer.solve(dt), numba_missing
        ),
        Method(
            "scipy_lsoda",
            "SciPy LSODA, Python RHS",
            False,
            "rtol=atol",
            TOLERANCES,
            lambda tol: lambda: scipy_peers.solve("LSODA", tol, tol),
            scipy_missing,
        ),
        Method(
            "scipy_dop853",
            "SciPy DOP853, Python RHS",
            False,
            "rtol=atol",
            TOLERANCES,
            lambda tol: lambda: scipy_peers.solve("DOP853", tol, tol),
            scipy_missing,
        ),
        Method(
            "diffrax_tsit5",
            "diffrax Tsit5, jit",
            False,
            "rtol=atol",
            TOLERANCES,
            lambda tol: lambda: diffrax_peer.solve("Tsit5", tol, tol),
            diffrax_missing,
        ),
        Method(
            "diffrax_dopri8",
            "diffrax Dopri8, jit",
            False,
            "rtol=atol",
            TOLERANCES,
            lambda tol: lambda: diffrax_peer.solve("Dopri8", tol, tol),
            diffrax_missing,
        ),
    ]


def measure(method_list: list[Method], repeats: int = REPEATS) -> dict:
    """Error and timings of every setting of every available method, all interleaved.

    Parameters
    ----------
    method_list : list of Method
    repeats : int
        Steady-state calls per contender.

    Returns
    -------
    dict
        Per method name: ``label, ours, setting, unavailable`` and ``runs``, a list of
        ``{setting, error, best_s, median_s, first_call_s, repeats}`` (or ``failed``).
    """
    contenders = {
        (meth.name, s): meth.make(s) for meth in method_list if meth.unavailable is None for s in meth.settings
    }
    timings, results = timing.interleaved(contenders, repeats)
    out = {}
    for meth in method_list:
        runs = []
        if meth.unavailable is None:
            for s in meth.settings:
                result = results[(meth.name, s)]
                if isinstance(result, Exception):
                    runs.append({"setting": s, "failed": f"{type(result).__name__}: {result}"})
                else:
                    runs.append({"setting": s, "error": reference.error(result), **timings[(meth.name, s)].as_dict()})
        out[meth.name] = {
            "label": meth.label,
            "ours": meth.ours,
            "setting": meth.setting,
            "unavailable": meth.unavailable,
            "runs": runs,
        }
    return out


def equal_accuracy(data: dict, target: float = TARGET) -> dict:
    """Each method's fastest run (best time) with error <= ``target``, and the speedups of ours over numbalsoda.

    Parameters
    ----------
    data : dict
        The output of :func:`measure`.
    target : float
        The accuracy to reach.

    Returns
    -------
    dict
        ``target``; ``fastest``: per method ``{setting, error, best_s, median_s}`` or None if no run
        reaches it; ``speedup_vs_numbalsoda``: per method of ours and for the best of ours
        (``"ours"``), numbalsoda's best time / ours (and ``..._median`` from the medians), or None.
    """
    fastest = {}
    for name, entry in data.items():
        # error 0 is DOP853 at the reference's own setting: the reference itself, not a measurement
        reached = [r for r in entry["runs"] if "error" in r and 0 < r["error"] <= target]
        best = min(reached, key=lambda r: r["best_s"]) if reached else None
        fastest[name] = None if best is None else {k: best[k] for k in ("setting", "error", "best_s", "median_s")}
    ours = [name for name, entry in data.items() if entry["ours"] and fastest[name] is not None]
    best_ours = min(ours, key=lambda name: fastest[name]["best_s"]) if ours else None
    peer = fastest.get("numbalsoda")
    speedup, speedup_median = {}, {}
    for name in [*ours, "ours"]:
        mine = fastest[best_ours if name == "ours" else name] if ours else None
        speedup[name] = peer["best_s"] / mine["best_s"] if peer and mine else None
        speedup_median[name] = peer["median_s"] / mine["median_s"] if peer and mine else None
    return {
        "target": target,
        "fastest": fastest,
        "best_of_ours": best_ours,
        "speedup_vs_numbalsoda": speedup,
        "speedup_vs_numbalsoda_median": speedup_median,
    }


def machine() -> str:
    """One line about this machine: CPU model, CPUs available, Python, load average."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            model = next((line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name")), model)
    except OSError:
        pass
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = f", load {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    return f"{model}, {cpus} CPUs, Python {platform.python_version()}{load}"


def figure(data: dict, *, title: str, target: float = TARGET):
    """The work-precision diagram: error vs best time, log-log, one line with markers per method.

    Parameters
    ----------
    data : dict
        The output of :func:`measure`.
    title : str
        Second title line (the machine).
    target : float
        Accuracy marked with a vertical line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax = fig.add_subplot()
    markers = itertools.cycle("os^vD<>ph*XP")
    for entry in data.values():
        # error 0 is DOP853 at the reference's own setting: not a measurement, so not drawn
        runs = [r for r in entry["runs"] if "error" in r and 0 < r["error"] < math.inf]
        if not runs:
            continue
        ax.loglog(
            [r["error"] for r in runs],
            [r["best_s"] * 1e3 for r in runs],
            marker=next(markers),
            linestyle="-" if entry["ours"] else "--",
            linewidth=2.2 if entry["ours"] else 1.2,
            markersize=5,
            label=f"{entry['label']} ({entry['setting']})",
        )
    ax.axvline(target, color="0.4", linewidth=0.8, linestyle=":")
    ax.text(target, ax.get_ylim()[0], f" target {target:g}", ha="left", va="bottom", fontsize=8, color="0.35")
    ax.axvspan(ax.get_xlim()[0], 1e-8, color="0.9", zorder=0)
    ax.text(
        1e-8,
        ax.get_ylim()[1],
        " reference-limited\n (DOP853 1e-12: ~3e-9) ",
        ha="right",
        va="top",
        fontsize=8,
        color="0.35",
    )
    ax.set_xlabel("max |error| over all states and output times vs DOP853 at rtol = atol = 1e-12 (m, rad, m/s, rad/s)")
    ax.set_ylabel("time per run, best of repeats (ms)")
    ax.set_title(f"Work-precision, case 1 (20 s, 2001 outputs)\n{title}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.legend(fontsize=8, loc="outside lower center", ncols=2)
    return fig


def _print_table(data: dict, fair: dict) -> None:
    for name, entry in data.items():
        if entry["unavailable"]:
            print(f"  {name}: not run: {entry['unavailable']}")
            continue
        print(f"  {entry['label']} ({entry['setting']}):")
        for r in entry["runs"]:
            if "failed" in r:
                print(f"    {r['setting']:<9g} failed: {r['failed']}")
            else:
                mark = "*" if r["error"] == 0 else " "
                print(
                    f"    {r['setting']:<9g} error {r['error']:9.2e}{mark}  best {r['best_s'] * 1e3:9.3f} ms   "
                    f"median {r['median_s'] * 1e3:9.3f} ms   first call {r['first_call_s'] * 1e3:9.1f} ms"
                )
    print("  (* the reference itself)")
    print(f"  time at equal accuracy (max |error| <= {fair['target']:g}):")
    for name, best in fair["fastest"].items():
        text = (
            f"not run: {data[name]['unavailable']}"
            if data[name]["unavailable"]
            else "no run reaches it"
            if best is None
            else (
                f"{data[name]['setting']} = {best['setting']:g}: {best['best_s'] * 1e3:.3f} ms (median "
                f"{best['median_s'] * 1e3:.3f} ms), error {best['error']:.1e}"
            )
        )
        print(f"    {name:<16} {text}")
    for name, ratio in fair["speedup_vs_numbalsoda"].items():
        if ratio is not None:
            print(
                f"    speedup of {name} over numbalsoda: {ratio:.3g}x (from medians "
                f"{fair['speedup_vs_numbalsoda_median'][name]:.3g}x)"
            )


def run() -> dict:
    """Measure, print, draw ``bench/work_precision.png``, and return the results for ``bench/results.json``."""
    start = time.perf_counter()
    ref = reference.case1()
    reference_s = time.perf_counter() - start
    method_list = methods()
    data = measure(method_list)
    fair = equal_accuracy(data)
    when = time.strftime("%Y-%m-%d %H:%M")
    title = f"{machine()}, {when}; {REPEATS} interleaved repeats each"
    print(
        f"case 1, 20 s, {N_POINTS} outputs; error vs DOP853 at rtol = atol = {reference.RTOL:g} "
        f"(built in {reference_s:.2f} s); {REPEATS} interleaved repeats per contender; {machine()}"
    )
    _print_table(data, fair)
    fig = figure(data, title=title)
    save_figure(fig, FIGURE, dpi=120)  # atomic: the old figure stays whole until the new one is
    print(f"  wrote {FIGURE}")
    ratio, skipped = fair["speedup_vs_numbalsoda"].get("ours"), None
    if data["numbalsoda"]["unavailable"]:
        skipped = f"numbalsoda not run: {data['numbalsoda']['unavailable']}"
    elif fair["best_of_ours"] is None:
        ratio = 0.0  # none of our runs reaches the target: that fails the floor
    elif ratio is None:
        skipped = f"no run of numbalsoda reaches {TARGET:g}"
    return {
        "case": {"x0": list(CASE1), "t_final": T_FINAL, "n_points": N_POINTS},
        "reference": {
            "method": "scipy DOP853",
            "rtol": reference.RTOL,
            "atol": reference.ATOL,
            "build_s": reference_s,
            "final_state": ref[-1].tolist(),
        },
        "repeats": REPEATS,
        "machine_line": machine(),
        "methods": data,
        "equal_accuracy": fair,
        "figure": FIGURE.name,
        "floor_checks": [floors.check("work_precision.single_run_vs_numbalsoda", ratio, skipped=skipped)],
    }


if __name__ == "__main__":
    run()
