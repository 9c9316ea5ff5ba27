"""``python -m bench [NAME ...]``: run the benchmark modules and merge their results into bench/results.json.

Each module ``bench/<name>.py`` provides ``run() -> dict``; its dict is stored
under ``<name>`` in the JSON, so modules can be run one at a time.
"""

from __future__ import annotations

import importlib
import json
import platform
import sys
import time
from pathlib import Path

MODULES = ("simulate", "stability")
RESULTS = Path(__file__).resolve().parent / "results.json"


def main(argv: list[str]) -> int:
    names = argv or [m for m in MODULES if (RESULTS.parent / f"{m}.py").exists()]
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    for name in names:
        if name not in MODULES:
            print(f"error: unknown benchmark {name!r}; expected one of {', '.join(MODULES)}", file=sys.stderr)
            return 2
        module = importlib.import_module(f"bench.{name}")
        print(f"== {name}")
        results[name] = module.run()
        results[name]["machine"] = {"python": platform.python_version(), "cpus": _cpus(),
                                    "when": time.strftime("%Y-%m-%d %H:%M:%S")}
    RESULTS.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    print(f"wrote {RESULTS}")
    return 0


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
