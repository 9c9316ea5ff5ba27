"""The benchmark tables, rendered from bench/results.json (so no speed claim drifts from a run).

:func:`render` is the full form (the docs' Benchmarks page); :func:`render_headline` the floors
only, which ``python -m bench.report`` writes into README.md between ``<!-- benchmarks -->`` and
``<!-- /benchmarks -->``.  ``python -m bench`` calls it after every run, and tests/test_readme.py
checks that the README holds exactly the rendering of the committed results.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from pendulum._files import write_text

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results.json"
README = ROOT / "README.md"
START, END = "<!-- benchmarks -->", "<!-- /benchmarks -->"

NAMES = {
    "pendulum_adaptive": "pendulum.simulate, adaptive (ours)",
    "pendulum_auto": "pendulum.simulate, auto: DOP853 / BDF (ours)",
    "pendulum_dopri5": "pendulum.simulate, DOPRI5 (ours)",
    "pendulum_dop853": "pendulum.simulate, DOP853 (ours)",
    "pendulum_cvodes": "pendulum.simulate, CVODES (ours)",
    "pendulum_rk4": "pendulum.simulate, RK4 (ours)",
    "numbalsoda": "numbalsoda LSODA, numba cfunc RHS",
    "numba_rk4": "numba RK4",
    "diffrax_tsit5": "diffrax Tsit5 (jit)",
    "diffrax_dopri8": "diffrax Dopri8 (jit)",
    "scipy_lsoda": "SciPy LSODA",
    "scipy_dop853": "SciPy DOP853",
}


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3g} ms"


def _ratio(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}x"


def render(results: dict) -> str:
    """Markdown of the benchmark results (tables with the floors), from a results.json dict."""
    lines = [START, ""]
    wp = results.get("work_precision")
    if wp:
        eq = wp["equal_accuracy"]
        target = eq.get("target_error", 1e-6)
        lines += [
            f"**Single run at equal accuracy** (`make bench`; {wp.get('machine_line', '')}; "
            "case 1, 20 s, 2001 outputs; "
            f"error = max abs error over all states and outputs vs SciPy DOP853 at 1e-12; each method's fastest run "
            f"with error <= {target:g}, best of {wp.get('repeats', '?')} interleaved repetitions; work-precision "
            "diagram: `bench/work_precision.png`):",
            "",
            "| method | tolerance or step | error | time (best) |",
            "|---|---|---|---|",
        ]
        reached = {name: row for name, row in eq["fastest"].items() if row is not None}  # None: not run, or never there
        for name, row in sorted(reached.items(), key=lambda item: item[1]["best_s"]):
            label = NAMES.get(name, name)
            lines.append(f"| {label} | {row['setting']:g} | {row['error']:.2g} | {_ms(row['best_s'])} |")
        missing = [NAMES.get(name, name) for name, row in eq["fastest"].items() if row is None]
        if missing:
            lines.append(f"| {', '.join(missing)} | not run here, or never within {target:g} | | |")
        lines.append("")
    batch = results.get("batch")
    if batch:
        lines += [
            f"**Batch** ({batch['runs']:,} runs x {batch['t_final']:g} s, x0 = [0.01, theta0, 0, 0], theta0 over "
            f"[-pi, pi]; final states; errors vs DOP853 at 1e-12 on a {batch['reference']['subset']}-run subset; "
            f"best of {batch['repeats']}):",
            "",
            "| contender | threads | time | runs/s per thread | median / 99th pct error |",
            "|---|---|---|---|---|",
        ]
        for name, side in batch["sides"].items():
            errors = side["errors_vs_dop853"]
            lines.append(
                f"| {name.rsplit('_', 2)[0]} | {side['threads']} | {side['best_s']:.3g} s | "
                f"{side['runs_per_s_per_thread']:.0f} | {errors['median']:.2g} / {errors['p99']:.2g} |"
            )
        lines.append("")
    lines += _double_cartpole_lines(results.get("double_cartpole"))
    stability = results.get("stability")
    if stability:
        lines += [
            f"**Stability verdicts** ({stability['n']:,} random gain sets, paper's plant; verdicts identical to the "
            f"eigenvalues: {stability['verdicts_identical']}): `pendulum.is_admissible` "
            f"{_ms(stability['routh_hurwitz_s'])} warm and {_ms(stability['routh_hurwitz_first_call_s'])} on the first "
            "call of a new process (compiling into an empty cache: "
            f"{_ms(stability['routh_hurwitz_first_call_empty_cache_s'])}); "
            f"`numpy.linalg.eigvals` on the upright Jacobians alone {_ms(stability['eigvals_up_s'])}.",
            "",
        ]
    lines += _floor_lines(results)
    lines.append(END)
    return "\n".join(lines)


def _double_cartpole_lines(double: dict | None) -> list[str]:
    """The double cart-pole's batch table (no floor: the ratios are reported, not checked)."""
    if not double:
        return []
    bars = "; ".join(
        f"{name}: median <= {b['median_bar']:g}, 99th pct <= {b['p99_bar']:g}" for name, b in double["bars"].items()
    )
    lines = [
        f"**Double cart-pole batch** ({double['runs']:,} runs x {double['t_final']:g} s under LQR from x, theta1, "
        f"theta2 uniform in +-{double['spread']:g}; final states; error = max abs final-state error vs DOP853 at 1e-12 "
        f"on a {double['reference']['subset']}-run subset, bars {bars}; best of {double['repeats']}; no floor):",
        "",
        "| contender | bar | setting | threads | time | runs/s | median / 99th pct error |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = [side for side in double["sides"].values() if "failed" not in side]
    for side in sorted(rows, key=lambda s: (-s["threads"], s["bar"] or "", s["contender"])):
        errors = side["errors_vs_dop853"]
        lines.append(
            f"| {side['contender']} | {side['bar'] or 'none met'} | {side['setting']} | {side['threads']} | "
            f"{side['best_s']:.3g} s | {side['runs_per_s']:.3g} | {errors['median']:.2g} / {errors['p99']:.2g} |"
        )
    ratios = [
        f"{label.replace('_', ' ')}, {key.replace('_', ' ')}: {value['best']:.3g}x"
        for label, table in double["speedups_vs_numba_prange"].items()
        for key, value in table.items()
        if value is not None
    ]
    first = ", ".join(f"{name.replace('_', ' ')} {_ms(seconds)}" for name, seconds in double["first_calls_s"].items())
    return [
        *lines,
        "",
        f"Speedups over the numba prange RK4 (its time / ours): {'; '.join(ratios)}.",
        "",
        f"First calls (4 runs, new interpreter): {first}.",
        "",
    ]


def _floor_lines(results: dict) -> list[str]:
    """The table of every benchmark's floor checks (empty if there are none)."""
    checks = [c for module in results.values() if isinstance(module, dict) for c in module.get("floor_checks", [])]
    if not checks:
        return []
    lines = [
        "**Floors** (`make bench` exits non-zero, naming the comparison, when one fails):",
        "",
        "| comparison | ratio | floor | target | passed |",
        "|---|---|---|---|---|",
    ]
    for c in checks:
        status = "skipped" if c["passed"] is None else ("yes" if c["passed"] else "**no**")
        floor = f"{c['floor']:g}x" + (" (placeholder)" if c.get("placeholder") else "")
        target = "" if c.get("target") is None else f"{c['target']:g}x"
        lines.append(f"| {c['name']} | {_ratio(c['ratio'])} | {floor} | {target} | {status} |")
    return [*lines, ""]


def render_headline(results: dict) -> str:
    """The short form, for a README that leaves the full tables to the docs: the floors' ratios only."""
    return "\n".join([START, "", *(_floor_lines(results) or [""]), END])


def current_section(text: str) -> str:
    """The README's benchmark section as it stands, markers included."""
    start, end = text.index(START), text.index(END) + len(END)
    return text[start:end]


def main() -> int:
    results = json.loads(RESULTS.read_text())
    text = README.read_text()
    if START not in text or END not in text:
        print(f"error: README.md has no {START} ... {END} section", file=sys.stderr)
        return 1
    write_text(README, text.replace(current_section(text), render_headline(results)))  # atomic
    print(f"wrote the benchmark section of {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
