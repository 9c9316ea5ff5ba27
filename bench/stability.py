"""Admissibility verdict for 1,000,000 random gain sets: Routh-Hurwitz vs batched eigenvalues.

Both paths start from the same (B, 6) gain array and the paper's plant:

- Routh-Hurwitz: :func:`pendulum.is_admissible` (generated characteristic
  coefficients of both equilibria, closed-form Hurwitz determinants, numpy);
- eigenvalues: the generated Jacobians A_up and A_down evaluated with numpy
  over the batch, then ``numpy.linalg.eigvals`` on each (B, 4, 4) stack;
  admissible where max Re(up) < 0 < max Re(down).

Every timing follows a warm-up run; the Routh-Hurwitz one is the best of
``REPEATS``, the (slow) eigenvalue one a single run.  The ratio uses the
eigenvalue step alone (the Jacobian build is reported separately), so it is
the conservative one.  Run ``python -m bench stability``.
"""

from __future__ import annotations

import time

import numpy as np

from pendulum import Params, is_admissible
from pendulum.functions import numpy_expressions

N = 1_000_000
REPEATS = 3
FLOOR = 20.0


def random_gains(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 6) gains on both sides of every condition, around the paper's (2, 140, 6, 60)."""
    return np.column_stack([
        rng.uniform(-2, 20, n), rng.uniform(0, 400, n), rng.uniform(-2, 30, n),
        rng.uniform(-10, 200, n), rng.uniform(0, 5, n), np.zeros(n),
    ])


def jacobians(which: str, gains: np.ndarray, params: np.ndarray) -> np.ndarray:
    """(B, 4, 4) generated Jacobians at an equilibrium, evaluated with numpy."""
    rows = numpy_expressions(f"A_{which}")(gains.T, params, np)[0]
    ref = gains[:, 0]
    return np.stack([np.stack(np.broadcast_arrays(*row, ref)[:4], axis=-1) for row in rows], axis=-2).astype(float)


def _best(func, repeats: int = REPEATS):
    func()  # warm-up: page in the buffers
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return min(times), result


def run(n: int = N) -> dict:
    rng = np.random.default_rng(4)
    gains = random_gains(rng, n)
    params = Params()
    p = params.vector()

    t_rh, rh = _best(lambda: is_admissible(params, gains))
    t_jac, (A_up, A_down) = _best(lambda: (jacobians("up", gains, p), jacobians("down", gains, p)), repeats=1)

    def by_eigenvalues():
        up = np.linalg.eigvals(A_up).real.max(axis=1)
        down = np.linalg.eigvals(A_down).real.max(axis=1)
        return (up < 0) & (down > 0)

    t_eig, eig = _best(by_eigenvalues, repeats=1)
    result = {
        "n": n,
        "routh_hurwitz_s": round(t_rh, 4),
        "eigvals_s": round(t_eig, 4),
        "jacobians_s": round(t_jac, 4),
        "speedup": round(t_eig / t_rh, 1),
        "speedup_including_jacobians": round((t_eig + t_jac) / t_rh, 1),
        "floor": FLOOR,
        "verdicts_identical": bool(np.array_equal(rh, eig)),
        "disagreements": int(np.sum(rh != eig)),
        "admissible": int(rh.sum()),
    }
    print(f"{n:,} gain sets, paper's plant; admissible: {result['admissible']:,}")
    print(f"  Routh-Hurwitz (is_admissible)    {t_rh:8.4f} s")
    print(f"  numpy.linalg.eigvals, up + down  {t_eig:8.4f} s   (Jacobians built in {t_jac:.4f} s more)")
    print(f"  speedup {result['speedup']}x (floor {FLOOR:g}x); verdicts identical: {result['verdicts_identical']}")
    return result


if __name__ == "__main__":
    run()
