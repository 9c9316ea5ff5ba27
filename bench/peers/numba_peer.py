"""numba peer: fixed-step classical RK4 compiled with ``numba.njit``; one run, and a ``prange`` batch of runs.

The single run follows the same step rule as the library's RK4 (each output
interval cut into ``ceil(interval / dt)`` equal steps, so every output time is
hit), written here independently.  The batch integrates each run to
``t_final`` and keeps only its final state; its runs are spread over threads
with ``numba.prange``.  Both are compiled on their first call (numba's
lazy compilation, not cached on disk), so the first-call cost can be reported
apart.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from bench.peers._case import CASE1, GAINS, N_POINTS, PLANT, T_FINAL

__all__ = ["available", "batch_final", "compiled", "solve"]

M, m, l, g, beta, J = (PLANT[k] for k in ("M", "m", "l", "g", "beta", "J"))
k1, k2, k3, k4, c, x_ref = (GAINS[k] for k in ("k1", "k2", "k3", "k4", "c", "x_ref"))


def available() -> str | None:
    """``None`` if numba imports, else why not.

    Returns
    -------
    str or None
        The reason this peer cannot run, or ``None``.
    """
    try:
        import numba  # noqa: F401
    except ImportError as error:
        return f"numba does not import ({error}); install the extra: pip install -e '.[bench]'"
    return None


def _steps(interval: float, dt: float) -> int:
    """Equal RK4 steps of at most ``dt`` that fit exactly in ``interval``."""
    return max(1, math.ceil(interval / dt * (1 - 1e-12)))


@cache
def compiled():
    """The numba kernels ``(grid, batch)``, built once per process (compilation happens on their first call).

    Returns
    -------
    tuple of numba dispatchers
        ``grid(x0 (4,), h, steps_per_interval, n_intervals) -> (n_intervals + 1, 4)`` and
        ``batch(x0 (B, 4), h, steps) -> (B, 4)``.
    """
    from numba import njit, prange

    @njit(inline="always")
    def rhs(x, th, xd, thd):
        st, ct = math.sin(th), math.cos(th)
        force = k1 * (x - x_ref) + k2 * st + (k3 - c * thd * thd) * xd + k4 * thd  # law (9)
        a11, a12, a22 = M + m, m * l * ct, J + m * l * l  # eqs. (1)-(2), mass matrix
        b1, b2 = force - beta * xd + m * l * st * thd * thd, m * g * l * st
        det = a11 * a22 - a12 * a12
        return xd, thd, (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det

    @njit(inline="always")
    def rk4_step(x, th, xd, thd, h):
        a0, a1, a2, a3 = rhs(x, th, xd, thd)
        b0, b1, b2, b3 = rhs(x + 0.5 * h * a0, th + 0.5 * h * a1, xd + 0.5 * h * a2, thd + 0.5 * h * a3)
        c0, c1, c2, c3 = rhs(x + 0.5 * h * b0, th + 0.5 * h * b1, xd + 0.5 * h * b2, thd + 0.5 * h * b3)
        d0, d1, d2, d3 = rhs(x + h * c0, th + h * c1, xd + h * c2, thd + h * c3)
        w = h / 6.0
        return (
            x + w * (a0 + 2 * b0 + 2 * c0 + d0),
            th + w * (a1 + 2 * b1 + 2 * c1 + d1),
            xd + w * (a2 + 2 * b2 + 2 * c2 + d2),
            thd + w * (a3 + 2 * b3 + 2 * c3 + d3),
        )

    @njit
    def grid(x0, h, steps_per_interval, n_intervals):
        out = np.empty((n_intervals + 1, 4))
        x, th, xd, thd = x0[0], x0[1], x0[2], x0[3]
        out[0] = x0
        for i in range(n_intervals):
            for _ in range(steps_per_interval):
                x, th, xd, thd = rk4_step(x, th, xd, thd, h)
            out[i + 1, 0], out[i + 1, 1], out[i + 1, 2], out[i + 1, 3] = x, th, xd, thd
        return out

    @njit(parallel=True)
    def batch(x0, h, steps):
        out = np.empty_like(x0)
        for r in prange(x0.shape[0]):
            x, th, xd, thd = x0[r, 0], x0[r, 1], x0[r, 2], x0[r, 3]
            for _ in range(steps):
                x, th, xd, thd = rk4_step(x, th, xd, thd, h)
            out[r, 0], out[r, 1], out[r, 2], out[r, 3] = x, th, xd, thd
        return out

    return grid, batch


def solve(dt: float, *, x0=CASE1, t_final: float = T_FINAL, n_points: int = N_POINTS) -> np.ndarray:
    """One RK4 run on ``n_points`` evenly spaced times over [0, t_final], step ``dt`` or slightly less.

    Parameters
    ----------
    dt : float
        Largest step, s.
    x0 : sequence of 4 floats
        Initial state (default: case 1).
    t_final : float
        End time, s.
    n_points : int
        Number of output times, including 0 and ``t_final``.

    Returns
    -------
    numpy.ndarray, shape (n_points, 4)
        The states at the output times.

    Examples
    --------
    >>> solve(1e-3, t_final=1.0, n_points=11).shape  # doctest: +SKIP
    (11, 4)
    """
    grid, _ = compiled()
    interval = t_final / (n_points - 1)
    steps = _steps(interval, dt)
    return grid(np.array(x0, dtype=float), interval / steps, steps, n_points - 1)


def batch_final(x0, t_final: float, dt: float, *, threads: int | None = None) -> np.ndarray:
    """Final states of many RK4 runs (step ``dt`` or slightly less), the runs spread over threads by ``prange``.

    Parameters
    ----------
    x0 : array_like, shape (B, 4)
        Initial states.
    t_final : float
        End time, s.
    dt : float
        Largest step, s.
    threads : int, optional
        numba threads for this call (default: numba's default, the CPUs available).

    Returns
    -------
    numpy.ndarray, shape (B, 4)
        States at ``t_final`` (NaN or inf where a run overflowed).

    Examples
    --------
    >>> batch_final([[0.0, 0.0, 0.0, 0.0]], 1.0, 1e-3).tolist()  # doctest: +SKIP
    [[0.0, 0.0, 0.0, 0.0]]
    """
    import numba

    _, batch = compiled()
    steps = _steps(t_final, dt)
    x0 = np.ascontiguousarray(x0, dtype=float)
    previous = numba.get_num_threads()
    numba.set_num_threads(threads or previous)
    try:
        with np.errstate(all="ignore"):
            return batch(x0, t_final / steps, steps)
    finally:
        numba.set_num_threads(previous)
