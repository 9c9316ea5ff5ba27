"""SciPy peers: ``scipy.integrate.solve_ivp`` with LSODA, DOP853 or RK45 on a plain Python right-hand side.

This is what a careful user writes without any compiler: eqs. (1)-(2) solved
for the accelerations by Cramer's rule, law (9) inline, scalar ``math``
calls (faster than numpy for four numbers).  It is also the source of the
DOP853 references (:mod:`bench.reference`).
"""

from __future__ import annotations

import math

import numpy as np

from bench.peers._case import CASE1, GAINS, N_POINTS, PLANT, T_FINAL

__all__ = ["METHODS", "available", "final_states", "rhs", "solve"]

#: The ``solve_ivp`` methods offered here.
METHODS = ("LSODA", "DOP853", "RK45")

M, m, l, g, beta, J = (PLANT[k] for k in ("M", "m", "l", "g", "beta", "J"))
k1, k2, k3, k4, c, x_ref = (GAINS[k] for k in ("k1", "k2", "k3", "k4", "c", "x_ref"))


def available() -> str | None:
    """``None`` if SciPy imports, else why not.

    Returns
    -------
    str or None
        The reason this peer cannot run, or ``None``.
    """
    try:
        import scipy.integrate  # noqa: F401
    except ImportError as error:
        return f"scipy does not import ({error}); install the extra: pip install -e '.[bench]'"
    return None


def rhs(_t: float, s) -> list[float]:
    """Right-hand side ``[xdot, thetadot, xddot, thetaddot]`` of eqs. (1)-(2) under law (9).

    Parameters
    ----------
    _t : float
        Time, s (unused: the closed loop is autonomous).
    s : sequence of 4 floats
        State ``[x, theta, xdot, thetadot]``.

    Returns
    -------
    list of 4 floats
        Its time derivative.

    Examples
    --------
    >>> [round(v, 9) for v in rhs(0.0, [0.0, 0.0, 0.0, 0.0])]
    [0.0, 0.0, 0.0, 0.0]
    """
    x, th, xd, thd = s
    st, ct = math.sin(th), math.cos(th)
    u = k1 * (x - x_ref) + k2 * st + (k3 - c * thd * thd) * xd + k4 * thd  # law (9)
    # eqs. (1)-(2): [[M + m, m l cos], [m l cos, J + m l^2]] [xdd, thdd] = [b1, b2]
    a11, a12, a22 = M + m, m * l * ct, J + m * l * l
    b1, b2 = u - beta * xd + m * l * st * thd * thd, m * g * l * st
    det = a11 * a22 - a12 * a12
    return [xd, thd, (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det]


def solve(
    method: str, rtol: float, atol: float, *, x0=CASE1, t_final: float = T_FINAL, n_points: int = N_POINTS
) -> np.ndarray:
    """One run on ``n_points`` evenly spaced times over [0, t_final].

    Parameters
    ----------
    method : {"LSODA", "DOP853", "RK45"}
        The ``solve_ivp`` method.
    rtol, atol : float
        Its tolerances.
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
        If ``solve_ivp`` reports a failure (its message is kept).

    Examples
    --------
    >>> solve("RK45", 1e-6, 1e-6, t_final=1.0, n_points=11).shape
    (11, 4)
    """
    from scipy.integrate import solve_ivp

    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    t_eval = np.linspace(0.0, t_final, n_points)
    solution = solve_ivp(rhs, (0.0, t_final), list(x0), method=method, rtol=rtol, atol=atol, t_eval=t_eval)
    if not solution.success:
        raise RuntimeError(f"solve_ivp {method} failed: {solution.message}")
    return solution.y.T


def final_states(x0, t_final: float, *, method: str = "DOP853", rtol: float = 1e-12, atol: float = 1e-12) -> np.ndarray:
    """Final states of many runs, one ``solve_ivp`` call each (SciPy has no batch mode).

    Parameters
    ----------
    x0 : array_like, shape (B, 4)
        Initial states.
    t_final : float
        End time, s.
    method : str
        The ``solve_ivp`` method (default DOP853).
    rtol, atol : float
        Its tolerances (default 1e-12, the reference setting).

    Returns
    -------
    numpy.ndarray, shape (B, 4)
        States at ``t_final``; a row of NaN where the solver failed.

    Examples
    --------
    >>> final_states([[0.0, 0.0, 0.0, 0.0]], 1.0).tolist()
    [[0.0, 0.0, 0.0, 0.0]]
    """
    from scipy.integrate import solve_ivp

    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    out = np.full(x0.shape, np.nan)
    for i, row in enumerate(x0):
        solution = solve_ivp(rhs, (0.0, t_final), list(row), method=method, rtol=rtol, atol=atol, t_eval=[t_final])
        if solution.success:
            out[i] = solution.y[:, -1]
    return out
