"""numbalsoda peer: LSODA (ODEPACK, via numbalsoda) on a right-hand side compiled by numba as a C callback.

The RHS is a ``numba.cfunc`` of numbalsoda's signature
``(t, u, du, p) -> None``; the plant and gains are compiled in as constants.
It is compiled on the first call of :func:`solve` (cached for the process),
so that the first-call cost can be reported apart.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from bench.peers._case import CASE1, GAINS, N_POINTS, PLANT, T_FINAL

__all__ = ["available", "compile_rhs", "solve"]

M, m, l, g, beta, J = (PLANT[k] for k in ("M", "m", "l", "g", "beta", "J"))
k1, k2, k3, k4, c, x_ref = (GAINS[k] for k in ("k1", "k2", "k3", "k4", "c", "x_ref"))


def available() -> str | None:
    """``None`` if numba and numbalsoda import, else why not.

    Returns
    -------
    str or None
        The reason this peer cannot run, or ``None``.
    """
    try:
        import numba  # noqa: F401
        import numbalsoda  # noqa: F401
    except (ImportError, OSError) as error:  # OSError: its liblsoda failed to load
        return (
            f"numbalsoda does not import ({error}); install the extra: pip install -e '.[bench]' "
            "(numbalsoda builds from source and needs a Fortran compiler, e.g. apt-get install gfortran)"
        )
    return None


@cache
def compile_rhs() -> int:
    """Compile the RHS callback (once per process) and return its address for ``numbalsoda.lsoda``.

    Returns
    -------
    int
        The C function pointer.
    """
    from numba import cfunc
    from numbalsoda import lsoda_sig

    @cfunc(lsoda_sig)
    def rhs(_t, u, du, _p):
        x, th, xd, thd = u[0], u[1], u[2], u[3]
        st, ct = math.sin(th), math.cos(th)
        force = k1 * (x - x_ref) + k2 * st + (k3 - c * thd * thd) * xd + k4 * thd  # law (9)
        a11, a12, a22 = M + m, m * l * ct, J + m * l * l  # eqs. (1)-(2), mass matrix
        b1, b2 = force - beta * xd + m * l * st * thd * thd, m * g * l * st
        det = a11 * a22 - a12 * a12
        du[0] = xd
        du[1] = thd
        du[2] = (a22 * b1 - a12 * b2) / det
        du[3] = (a11 * b2 - a12 * b1) / det

    return rhs.address


def solve(rtol: float, atol: float, *, x0=CASE1, t_final: float = T_FINAL, n_points: int = N_POINTS) -> np.ndarray:
    """One LSODA run on ``n_points`` evenly spaced times over [0, t_final].

    Parameters
    ----------
    rtol, atol : float
        LSODA's tolerances.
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
        If LSODA reports a failure.

    Examples
    --------
    >>> solve(1e-8, 1e-8, t_final=1.0, n_points=11).shape  # doctest: +SKIP
    (11, 4)
    """
    from numbalsoda import lsoda

    states, success = lsoda(
        compile_rhs(),
        np.array(x0, dtype=float),
        np.linspace(0.0, t_final, n_points),
        rtol=rtol,
        atol=atol,
        mxstep=1_000_000,
    )
    if not success:
        raise RuntimeError(f"numbalsoda lsoda failed at rtol={rtol:g}, atol={atol:g}")
    return states
