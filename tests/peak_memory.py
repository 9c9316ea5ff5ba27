"""Peak resident memory of a child process, read from its own ``/proc/self/status`` (``VmHWM``).

Not ``ru_maxrss``: on Linux that survives ``exec`` and starts from the RSS of the process that spawned
the child, so under a 450 MB pytest process every child reported at least 450 MB, and a difference of
two children's peaks was zero whatever they did.  ``VmHWM`` belongs to the child's own address space.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

#: Python source of a function ``vm_hwm()`` (bytes): pasted into a child's own code.
VM_HWM_SOURCE = """
def vm_hwm():
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")
"""

_WRAPPER = (
    VM_HWM_SOURCE
    + """
import atexit, os, runpy, sys
out = os.environ.pop("PENDULUM_TEST_PEAK_FILE")
atexit.register(lambda: open(out, "w").write(str(vm_hwm())))
sys.argv = ["pendulum", *sys.argv[1:]]
runpy.run_module("pendulum", run_name="__main__", alter_sys=True)
"""
)


def cli_peak_bytes(argv: list[str], cwd: str | os.PathLike, env: dict | None = None) -> int:
    """Run ``pendulum *argv`` in a fresh interpreter; its peak resident memory in bytes (exit 0 required)."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "peak"
        child_env = {**(os.environ if env is None else env), "PENDULUM_TEST_PEAK_FILE": str(out)}
        result = subprocess.run(
            [sys.executable, "-c", _WRAPPER, *argv], cwd=cwd, env=child_env, capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr[-2000:]
        return int(out.read_text())
