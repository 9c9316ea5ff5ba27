"""Peak memory of runs at the size limit stays within twice their output (issue 17, item 10).

Each case runs in a fresh interpreter that first imports pendulum and makes a tiny run of the same
method (its baseline: interpreter, numpy, casadi, the loaded library), then the large run, and prints
both peak resident set sizes (``VmHWM``, see :mod:`tests.peak_memory`).  The bound is the baseline plus twice the
bytes of the states asked for (runs x output times x 4 float64).  The cheap methods run at
:data:`pendulum.simulation.MAX_OUTPUT_VALUES`; RK4 in CasADi's virtual machine and the numpy batch,
which are slow, at a fraction of it, with the same bound on their own size.
"""

import json
import subprocess
import sys

import pytest

from pendulum.simulation import MAX_OUTPUT_VALUES
from tests.peak_memory import VM_HWM_SOURCE, cli_peak_bytes

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="VmHWM in /proc: Linux")

CHILD = (
    VM_HWM_SOURCE
    + """
import json, sys, warnings
import numpy as np
import pendulum
kind, method, runs, n = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
x0 = np.tile([0.01, np.pi, 0.0, 0.0], (runs, 1))
if kind == "single":
    pendulum.simulate(x0[0], 1.0, method=method, n_points=11)
    base = vm_hwm()
    traj = pendulum.simulate(x0[0], 10.0, method=method, n_points=n)
    traj.u
else:
    pendulum.simulate_batch(x0[:2], 1.0, method=method, n_points=11)
    base = vm_hwm()
    result = pendulum.simulate_batch(x0, 1.0, method=method, n_points=n)
peak = vm_hwm()
print(json.dumps({"base": base, "peak": peak}))
"""
)

LIMIT_POINTS = MAX_OUTPUT_VALUES // 4


def peak_memory(kind: str, method: str, runs: int, n_points: int) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, kind, method, str(runs), str(n_points)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.splitlines()[-1])


@pytest.mark.parametrize(
    ("kind", "method", "runs", "n_points"),
    [
        ("single", "dop853", 1, LIMIT_POINTS),
        ("single", "dopri5", 1, LIMIT_POINTS),
        ("single", "auto", 1, LIMIT_POINTS),
        ("single", "cvodes", 1, LIMIT_POINTS),
        ("single", "rk4", 1, LIMIT_POINTS // 5),
        ("batch", "rk4", 10_000, LIMIT_POINTS // 10_000),
        ("batch", "dop853", 10_000, LIMIT_POINTS // 10_000),
        ("batch", "rk4-numpy", 1_000, LIMIT_POINTS // 10_000),
    ],
)
def test_peak_memory_is_within_twice_the_output_above_the_baseline(kind, method, runs, n_points):
    output_bytes = runs * n_points * 4 * 8
    rss = peak_memory(kind, method, runs, n_points)
    extra = rss["peak"] - rss["base"]
    assert extra <= 2 * output_bytes, (
        f"{extra / 1e6:.0f} MB above the baseline for {output_bytes / 1e6:.0f} MB of states"
    )
    assert rss["base"] < 400e6  # the baseline itself: interpreter, numpy, casadi and pendulum


def test_the_size_limit_is_checked_before_anything_is_allocated():
    import pendulum

    with pytest.raises(ValueError, match=r"more than the limit of 5e\+07 \(400 MB\)"):
        pendulum.simulate([0.01, 3.14, 0, 0], 1.0, n_points=LIMIT_POINTS + 1)
    with pytest.raises(ValueError, match=r"\(4\.8 GB\), more than the limit"):
        pendulum.simulate_batch([[0.01, 3.14, 0, 0]] * 1000, 1.0, n_points=150_000)


def test_the_command_line_at_the_size_limit_holds_its_trajectory_and_metrics_within_twice_their_size(tmp_path):
    # What `pendulum simulate` keeps is the trajectory (t, states, u: 6 float64 per output time); its metrics
    # were 3.5 times the states at this size before their temporaries were freed one metric at a time.
    small = cli_peak_bytes(["simulate", "--case", "1", "--t-final", "10", "--n-points", "2001"], tmp_path)
    large = cli_peak_bytes(["simulate", "--case", "1", "--t-final", "10", "--n-points", str(LIMIT_POINTS)], tmp_path)
    trajectory_bytes = LIMIT_POINTS * 6 * 8
    assert large - small <= 2 * trajectory_bytes, f"{(large - small) / 1e6:.0f} MB for {trajectory_bytes / 1e6:.0f} MB"
