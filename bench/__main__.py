"""``python -m bench [NAME ...]``: run the benchmark modules and merge their results into bench/results.json.

Each module ``bench/<name>.py`` provides ``run() -> dict``; its dict is stored
under ``<name>`` in the JSON, so modules can be run one at a time.

A module's dict may hold ``"floor_checks"`` (see :func:`bench.floors.check`):
a speedup and the floor it must reach.  The run exits with status 1, naming the
benchmark and the comparison, when any check falls below its floor or a
module fails; the results of the others are still merged and written.  A
check whose peer is not installed is reported as skipped and does not fail.
"""

from __future__ import annotations

import importlib
import json
import platform
import sys
import time
import traceback
from pathlib import Path

from pendulum._files import write_text

MODULES = ("simulate", "stability", "work_precision", "batch", "double_cartpole", "envs", "optimal")
RESULTS = Path(__file__).resolve().parent / "results.json"


def main(argv: list[str]) -> int:
    names = argv or [m for m in MODULES if (RESULTS.parent / f"{m}.py").exists()]
    unknown = [name for name in names if name not in MODULES]
    if unknown:
        print(f"error: unknown benchmark {unknown[0]!r}; expected one of {', '.join(MODULES)}", file=sys.stderr)
        return 2
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    problems = []
    for name in names:
        print(f"== {name}", flush=True)
        try:
            module = importlib.import_module(f"bench.{name}")
            result = module.run()
        except Exception as error:  # one broken benchmark must not hide the others' results
            traceback.print_exc()
            problems.append(f"{name}: failed: {type(error).__name__}: {error}")
            continue
        result["machine"] = {
            "python": platform.python_version(),
            "cpus": _cpus(),
            "when": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        results[name] = result
        for check in result.get("floor_checks", []):
            problems.extend(_floor_problem(name, check))
    write_text(RESULTS, json.dumps(results, indent=2, sort_keys=True) + "\n")  # atomic: never half a file
    print(f"wrote {RESULTS}")
    from bench import report

    report.main()  # the README's benchmark section, from the results just written
    for line in problems:
        print(f"bench: {line}", file=sys.stderr)
    return 1 if problems else 0


def _floor_problem(name: str, check: dict) -> list[str]:
    placeholder = " (placeholder floor)" if check.get("placeholder") else ""
    if check["passed"] is None:
        print(f"bench: {name}: floor check {check['name']} skipped: {check['skipped']}", file=sys.stderr)
        return []
    line = f"{check['name']} = {check['ratio']:.3g}x, floor {check['floor']:g}x{placeholder}"
    if check["passed"]:
        print(f"  floor ok: {line}")
        return []
    return [f"{name}: BELOW FLOOR: {line}"]


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
