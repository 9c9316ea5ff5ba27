"""Memory stays bounded by the output size, whatever the number of steps per output interval.

CasADi's ``fold`` keeps every intermediate state of its loop; before the fix one output interval of
10^6 RK4 steps took 4.6 GB (simulate_batch) and 7 GB (simulate, rk4).  Each check runs in a fresh
interpreter and compares its peak resident memory with the same process before the run.
"""

import json
import subprocess
import sys

import pytest

from tests.peak_memory import VM_HWM_SOURCE

LIMIT_MB = 200

SCRIPT = (
    VM_HWM_SOURCE.replace("{", "{{").replace("}", "}}")
    + """
import json, sys
import numpy as np
import pendulum
x0 = [0.01, np.pi, 0.0, 0.0]
pendulum.simulate_batch(x0, 0.01, method="rk4")  # warm: imports, compiler, caches of a small run
pendulum.simulate(x0, 0.01, method="rk4", n_points=2)
before = vm_hwm() / 2**20
{call}
after = vm_hwm() / 2**20
print(json.dumps({{"growth_mb": after - before, "finite": bool(np.isfinite(out).all())}}))
"""
)

CALLS = {
    "simulate_batch rk4": "out = pendulum.simulate_batch(x0, 1000.0, method='rk4').final",
    "simulate rk4": "out = pendulum.simulate(x0, 1000.0, method='rk4', n_points=2).states",
}


@pytest.mark.slow
@pytest.mark.parametrize("name", CALLS)
def test_a_1000_s_run_with_two_outputs_grows_memory_by_less_than_200_mb(name, tmp_path):
    env_script = SCRIPT.format(call=CALLS[name])
    result = subprocess.run(
        [sys.executable, "-c", env_script],
        capture_output=True,
        text=True,
        timeout=300,
        env={"PENDULUM_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"},
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.splitlines()[-1])
    assert report["finite"]
    assert report["growth_mb"] < LIMIT_MB, report
