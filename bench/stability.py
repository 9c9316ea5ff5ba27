"""Admissibility verdict for 1,000,000 random gain sets: Routh-Hurwitz vs batched eigenvalues.

Both paths start from the same gain array and the paper's plant:

- Routh-Hurwitz: :func:`pendulum.is_admissible` (one fused compiled pass over
  the rows: emitted characteristic coefficients of both equilibria, the
  closed-form Hurwitz determinants and their rounding bound; exact rational
  counting for the rows within the bound);
- eigenvalues: ``numpy.linalg.eigvals`` on the (B, 4, 4) stack of upright
  Jacobians alone (the hanging half is implied by the upright one); the
  Jacobians are built beforehand and not counted, so the ratio is the
  conservative one.

Warm timings: equal repetitions of both, interleaved, best of each.  The first
call is measured apart, in a fresh interpreter whose compiled-code cache is
already filled (the one-time compilation is reported separately, from an
empty cache).  Run ``python -m bench stability``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.floors import check
from pendulum import Params, is_admissible
from pendulum.model import numpy_expressions

N = 1_000_000
REPEATS = 3
FLOOR = 50.0


def random_gains(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 6) gains on both sides of every condition, around the paper's (2, 140, 6, 60)."""
    return np.column_stack(
        [
            rng.uniform(-2, 20, n),
            rng.uniform(0, 400, n),
            rng.uniform(-2, 30, n),
            rng.uniform(-10, 200, n),
            rng.uniform(0, 5, n),
            np.zeros(n),
        ]
    )


def jacobians(which: str, gains: np.ndarray, params: np.ndarray) -> np.ndarray:
    """(B, 4, 4) generated Jacobians at an equilibrium, evaluated with numpy."""
    rows = numpy_expressions(f"A_unified_{which}")(gains.T, params)[0]
    ref = gains[:, 0]
    return np.stack([np.stack(np.broadcast_arrays(*row, ref)[:4], axis=-1) for row in rows], axis=-2).astype(float)


FIRST_CALL = """
import time, numpy as np
from bench.stability import random_gains
from pendulum import Params, is_admissible
gains = random_gains(np.random.default_rng(4), {n})
start = time.perf_counter()
is_admissible(gains, params=Params())
print(time.perf_counter() - start)
"""


def _first_call(n: int, env: dict) -> float:
    """Seconds of the first is_admissible call on n rows in a new interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", FIRST_CALL.format(n=n)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=Path(__file__).resolve().parent.parent,
    )
    return float(out.stdout.strip().splitlines()[-1])


HURWITZ_DEGREES = (50, 100, 200, 400)


def hurwitz_by_degree(degrees: tuple[int, ...] = HURWITZ_DEGREES) -> dict:
    """Seconds of :func:`pendulum.hurwitz` per degree, on the polynomials that need its multiprecision pass.

    Per degree n: the float coefficients of prod (s + r_k) for n roots r_k drawn from [0.5, 2] (a
    cluster: its float Routh array loses certainty above degree ~25, and the rounded coefficients
    leave some roots in the right half-plane at degree 200), of a Butterworth polynomial (roots
    on the left unit half-circle, likewise), and of n/2 conjugate pairs with moduli 1.2^k at angles
    2.0-2.9 rad (well conditioned: numpy's roots are right, all in Re s < 0).  ``numpy_right`` is
    numpy's count of roots with Re > 0, for comparison (unreliable for the first two).
    """
    from pendulum import hurwitz

    rng = np.random.default_rng(12)
    out = {}
    for n in degrees:
        angles = np.pi / 2 + (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * n)
        k = np.arange(n // 2) - n // 4
        pairs = 1.2**k * rng.uniform(0.97, 1.03, k.size) * np.exp(1j * rng.uniform(2.0, 2.9, k.size))
        cases = {
            "cluster": np.poly(-rng.uniform(0.5, 2, n)),
            "butterworth": np.real(np.poly(np.exp(1j * angles))),
            "geometric": np.real(np.poly(np.concatenate([pairs, pairs.conj()]))),
        }
        for name, coeffs in cases.items():
            if not np.all(np.isfinite(coeffs)):  # geometric above degree ~250: the coefficients overflow
                continue
            start = time.perf_counter()
            result = hurwitz(coeffs)
            seconds = time.perf_counter() - start
            numpy_right = int(np.sum(np.roots(coeffs).real > 0))
            out[f"{name}_{n}"] = {"seconds": round(seconds, 3), "right": int(result.right), "numpy_right": numpy_right}
            print(
                f"  hurwitz, degree {n:3d} {name:11s} {seconds:7.3f} s  right {int(result.right)} (numpy {numpy_right})"
            )
    return out


def run(n: int = N) -> dict:
    rng = np.random.default_rng(4)
    gains = random_gains(rng, n)
    params = Params()
    p = params.vector()
    with tempfile.TemporaryDirectory() as empty:
        env = dict(os.environ, PENDULUM_CACHE_DIR=empty)
        t_cold = _first_call(n, env)  # compiles the fused kernel into an empty cache
        t_first = min(_first_call(n, env) for _ in range(REPEATS))  # new process, cache filled
    start = time.perf_counter()
    A_up = jacobians("up", gains, p)
    t_jac = time.perf_counter() - start
    times = {"routh_hurwitz": [], "eigvals_up": []}
    rh = eig = None
    for _ in range(REPEATS):  # interleaved, equal repetitions
        start = time.perf_counter()
        rh = is_admissible(gains, params=params)
        times["routh_hurwitz"].append(time.perf_counter() - start)
        start = time.perf_counter()
        eig = np.linalg.eigvals(A_up).real.max(axis=1) < 0
        times["eigvals_up"].append(time.perf_counter() - start)
    t_rh, t_eig = min(times["routh_hurwitz"]), min(times["eigvals_up"])
    result = {
        "n": n,
        "repeats": REPEATS,
        "routh_hurwitz_s": round(t_rh, 4),
        "routh_hurwitz_first_call_s": round(t_first, 4),
        "routh_hurwitz_first_call_empty_cache_s": round(t_cold, 4),
        "eigvals_up_s": round(t_eig, 4),
        "jacobians_up_s": round(t_jac, 4),
        "speedup": round(t_eig / t_rh, 1),
        "speedup_first_call": round(t_eig / t_first, 1),
        "floor": FLOOR,
        "verdicts_identical": bool(np.array_equal(rh, eig)),
        "disagreements": int(np.sum(rh != eig)),
        "admissible": int(rh.sum()),
    }
    print(
        f"{n:,} gain sets, paper's plant; admissible: {result['admissible']:,}; verdicts identical to the "
        f"eigenvalues: {result['verdicts_identical']}"
    )
    print(f"  Routh-Hurwitz (is_admissible), warm   {t_rh:8.4f} s")
    print(f"  ... first call in a new process        {t_first:8.4f} s  (empty cache, compiling: {t_cold:.3f} s)")
    print(f"  numpy.linalg.eigvals, upright alone   {t_eig:8.4f} s  (Jacobians built in {t_jac:.3f} s more)")
    print(f"  speedup {result['speedup']}x warm, {result['speedup_first_call']}x first call (floor {FLOOR:g}x)")
    result["hurwitz_by_degree"] = hurwitz_by_degree()
    result["floor_checks"] = [
        check("stability.routh_hurwitz_vs_eigvals_up_warm", t_eig / t_rh, FLOOR),
        check("stability.routh_hurwitz_vs_eigvals_up_first_call", t_eig / t_first, FLOOR),
    ]
    return result


if __name__ == "__main__":
    run()
