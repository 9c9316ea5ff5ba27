"""diffrax peer: Tsit5 and Dopri8 with a PID step-size controller, under ``jax.jit``, float64 on the CPU.

One run saves on the output grid (``SaveAt(ts=...)``); the batch is the same
solve under ``jax.vmap``, saving the final state only.  The tolerances are
traced arguments, so each solver (and each batch size) is compiled once per
process, on its first call; that cost is reported apart by the benchmarks.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from bench.peers._case import CASE1, GAINS, N_POINTS, PLANT, T_FINAL

__all__ = ["SOLVERS", "available", "batch_final", "solve"]

#: The diffrax solvers offered here.
SOLVERS = ("Tsit5", "Dopri8")
#: Step limit of one solve (diffrax stops with an error past it).
MAX_STEPS = 1_000_000

M, m, l, g, beta, J = (PLANT[k] for k in ("M", "m", "l", "g", "beta", "J"))
k1, k2, k3, k4, c, x_ref = (GAINS[k] for k in ("k1", "k2", "k3", "k4", "c", "x_ref"))


def available() -> str | None:
    """``None`` if jax and diffrax import, else why not.

    Returns
    -------
    str or None
        The reason this peer cannot run, or ``None``.
    """
    try:
        import diffrax  # noqa: F401
        import jax  # noqa: F401
    except ImportError as error:
        return f"jax or diffrax does not import ({error}); install the extra: pip install -e '.[bench]'"
    return None


@cache
def _jax():
    import jax

    jax.config.update("jax_enable_x64", True)  # before any array is made: float64 throughout
    return jax


def _vector_field(_t, s, _args):
    import jax.numpy as jnp

    x, th, xd, thd = s[0], s[1], s[2], s[3]
    st, ct = jnp.sin(th), jnp.cos(th)
    force = k1 * (x - x_ref) + k2 * st + (k3 - c * thd * thd) * xd + k4 * thd  # law (9)
    a11, a12, a22 = M + m, m * l * ct, J + m * l * l  # eqs. (1)-(2), mass matrix
    b1, b2 = force - beta * xd + m * l * st * thd * thd, m * g * l * st
    det = a11 * a22 - a12 * a12
    return jnp.stack([xd, thd, (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det])


def _diffeqsolve(solver: str, y0, t_final: float, ts, rtol, atol):
    import diffrax

    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; expected one of {', '.join(SOLVERS)}")
    saveat = diffrax.SaveAt(ts=ts) if ts is not None else diffrax.SaveAt(t1=True)
    return diffrax.diffeqsolve(
        diffrax.ODETerm(_vector_field),
        getattr(diffrax, solver)(),
        t0=0.0,
        t1=t_final,
        dt0=1e-3,
        y0=y0,
        saveat=saveat,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=MAX_STEPS,
        throw=False,
    )


@cache
def _single(solver: str, t_final: float, n_points: int):
    jax = _jax()
    import jax.numpy as jnp

    ts = jnp.linspace(0.0, t_final, n_points)

    @jax.jit
    def run(y0, rtol, atol):
        solution = _diffeqsolve(solver, y0, t_final, ts, rtol, atol)
        return solution.ys, solution.result == diffrax_successful()

    return run


@cache
def _batch(solver: str, t_final: float):
    jax = _jax()

    @jax.jit
    def run(y0, rtol, atol):
        def one(y):
            solution = _diffeqsolve(solver, y, t_final, None, rtol, atol)
            return solution.ys[-1], solution.result == diffrax_successful()

        return jax.vmap(one)(y0)

    return run


def diffrax_successful():
    """diffrax's success code, for comparing with ``solution.result``."""
    import diffrax

    return diffrax.RESULTS.successful


def solve(
    solver: str, rtol: float, atol: float, *, x0=CASE1, t_final: float = T_FINAL, n_points: int = N_POINTS
) -> np.ndarray:
    """One run on ``n_points`` evenly spaced times over [0, t_final].

    Parameters
    ----------
    solver : {"Tsit5", "Dopri8"}
        The diffrax solver.
    rtol, atol : float
        Tolerances of the PID step-size controller.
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

    Raises
    ------
    RuntimeError
        If diffrax reports a failure (for example, more than ``MAX_STEPS`` steps).

    Examples
    --------
    >>> solve("Tsit5", 1e-8, 1e-8, t_final=1.0, n_points=11).shape  # doctest: +SKIP
    (11, 4)
    """
    jax = _jax()
    ys, ok = _single(solver, float(t_final), int(n_points))(jax.numpy.asarray(x0, dtype=float), rtol, atol)
    if not bool(ok):
        raise RuntimeError(f"diffrax {solver} failed at rtol={rtol:g}, atol={atol:g}")
    return np.asarray(ys)


def batch_final(x0, t_final: float, *, solver: str = "Tsit5", rtol: float = 1e-8, atol: float = 1e-8) -> np.ndarray:
    """Final states of many runs in one ``jax.vmap``-ed solve.

    Parameters
    ----------
    x0 : array_like, shape (B, 4)
        Initial states.
    t_final : float
        End time, s.
    solver : {"Tsit5", "Dopri8"}
        The diffrax solver.
    rtol, atol : float
        Tolerances of the PID step-size controller.

    Returns
    -------
    numpy.ndarray, shape (B, 4)
        States at ``t_final``; a row of NaN where diffrax reported a failure.

    Examples
    --------
    >>> batch_final([[0.0, 0.0, 0.0, 0.0]], 1.0).tolist()  # doctest: +SKIP
    [[0.0, 0.0, 0.0, 0.0]]
    """
    jax = _jax()
    final, ok = _batch(solver, float(t_final))(jax.numpy.asarray(x0, dtype=float), rtol, atol)
    final = np.array(final)
    final[~np.asarray(ok)] = math.nan
    return final
