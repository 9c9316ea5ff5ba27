"""numba peer of the double pendulum on a cart: its equations by hand, an LQR law, a ``prange`` batch of RK4 runs.

The equations are written here from the plant's conventions alone (no SymPy, no :mod:`pendulum`): state
``[x, theta1, theta2, xdot, theta1dot, theta2dot]``, angles from the upward vertical; link 1's centre of
mass at ``(x + l1 sin theta1, l1 cos theta1)``, the joint at ``(x + L1 sin theta1, L1 cos theta1)``, link 2's
centre of mass at ``joint + (l2 sin theta2, l2 cos theta2)``; inertias ``J1, J2`` about the centres of mass;
Rayleigh dissipation ``beta xdot^2/2 + b1 theta1dot^2/2 + b2 (theta2dot - theta1dot)^2/2``; gravity ``g``
down; the force ``F`` on the cart.  Lagrange's equations give ``D(q) qddot = f(q, qdot, F)`` with
(``a = m1 l1 + m2 L1``, ``s12 = sin(theta1 - theta2)``)::

    D = [[M + m1 + m2,  a cos th1,                   m2 l2 cos th2          ],
         [a cos th1,    J1 + m1 l1^2 + m2 L1^2,      m2 L1 l2 cos(th1 - th2)],
         [m2 l2 cos th2, m2 L1 l2 cos(th1 - th2),    J2 + m2 l2^2           ]]
    f = [F - beta xd + a sin th1 th1d^2 + m2 l2 sin th2 th2d^2,
         a g sin th1 - m2 L1 l2 s12 th2d^2 - b1 th1d + b2 (th2d - th1d),
         m2 g l2 sin th2 + m2 L1 l2 s12 th1d^2 - b2 (th2d - th1d)]

solved for ``qddot`` by Cramer's rule (D is symmetric positive definite), under the linear law
``F = -K . state`` with ``K`` passed in.  :func:`closed_loop` is that right-hand side in plain Python
(``math`` on scalars: the source of SciPy's DOP853 references); :func:`compiled` jit-compiles the same
function with ``numba.njit`` and builds the batch kernel, one fixed-step classical RK4 run per initial
state, spread over threads by ``numba.prange``, final states only.  The kernels are compiled on their
first call (not cached on disk), so the first-call cost can be reported apart.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache

import numpy as np

__all__ = ["PARAMETER_NAMES", "available", "batch_final", "closed_loop", "compiled", "scipy_rhs", "steps"]

#: The plant's parameters, in the order of the tuple ``p`` of :func:`closed_loop`.
PARAMETER_NAMES = ("M", "m1", "l1", "L1", "J1", "m2", "l2", "J2", "beta", "b1", "b2", "g")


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


def closed_loop(s, k, p):
    """Right-hand side of the double cart-pole under ``F = -K . state``: the state's time derivative.

    Parameters
    ----------
    s : sequence of 6 floats
        State ``[x, theta1, theta2, xdot, theta1dot, theta2dot]`` (m, rad, m/s, rad/s).
    k : sequence of 6 floats
        The gains ``K`` (N per unit of each state).
    p : sequence of 12 floats
        The plant, in the order :data:`PARAMETER_NAMES`.

    Returns
    -------
    tuple of 6 floats
        ``[xdot, theta1dot, theta2dot, xddot, theta1ddot, theta2ddot]``.

    Examples
    --------
    >>> p = (1.0, 0.2, 0.25, 0.5, 0.004, 0.15, 0.2, 0.002, 0.1, 1e-4, 1e-4, 9.81)
    >>> closed_loop((0.0,) * 6, (0.0,) * 6, p)
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    """
    M, m1, l1, L1, J1, m2, l2, J2, beta, b1, b2, g = p
    x, th1, th2, xd, th1d, th2d = s
    force = -(k[0] * x + k[1] * th1 + k[2] * th2 + k[3] * xd + k[4] * th1d + k[5] * th2d)
    s1, c1, s2, c2 = math.sin(th1), math.cos(th1), math.sin(th2), math.cos(th2)
    s12, c12 = math.sin(th1 - th2), math.cos(th1 - th2)
    a, e = m1 * l1 + m2 * L1, m2 * L1 * l2
    d11, d12, d13 = M + m1 + m2, a * c1, m2 * l2 * c2
    d22, d23, d33 = J1 + m1 * l1 * l1 + m2 * L1 * L1, e * c12, J2 + m2 * l2 * l2
    joint = b2 * (th2d - th1d)
    f1 = force - beta * xd + a * s1 * th1d * th1d + m2 * l2 * s2 * th2d * th2d
    f2 = a * g * s1 - e * s12 * th2d * th2d - b1 * th1d + joint
    f3 = m2 * g * l2 * s2 + e * s12 * th1d * th1d - joint
    # Cramer's rule on the symmetric D: the cofactors, then det by the first row
    c11, c12_, c13 = d22 * d33 - d23 * d23, d13 * d23 - d12 * d33, d12 * d23 - d13 * d22
    c22, c23, c33 = d11 * d33 - d13 * d13, d12 * d13 - d11 * d23, d11 * d22 - d12 * d12
    inv = 1.0 / (d11 * c11 + d12 * c12_ + d13 * c13)
    return (
        xd,
        th1d,
        th2d,
        (c11 * f1 + c12_ * f2 + c13 * f3) * inv,
        (c12_ * f1 + c22 * f2 + c23 * f3) * inv,
        (c13 * f1 + c23 * f2 + c33 * f3) * inv,
    )


def _tuples(K, params: Mapping[str, float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    k = tuple(float(v) for v in np.asarray(K, dtype=float).ravel())
    if len(k) != 6:
        raise ValueError(f"K must be 6 gains, got {len(k)}")
    return k, tuple(float(params[name]) for name in PARAMETER_NAMES)


def scipy_rhs(K, params: Mapping[str, float]):
    """``f(t, y)`` of :func:`closed_loop` for ``scipy.integrate`` (plain Python, no numba).

    Parameters
    ----------
    K : array_like, 6 floats
        The gains of ``F = -K . state``.
    params : mapping
        The plant's parameters by name (:data:`PARAMETER_NAMES`).

    Returns
    -------
    callable
        ``f(t, y) -> tuple of 6 floats``.
    """
    k, p = _tuples(K, params)

    def rhs(_t, y):
        return closed_loop(y.tolist(), k, p)

    return rhs


def steps(interval: float, dt: float) -> int:
    """Equal RK4 steps of at most ``dt`` that fit exactly in ``interval``."""
    return max(1, math.ceil(interval / dt * (1 - 1e-12)))


@cache
def compiled():
    """The numba kernels ``(rhs, batch)``, built once per process (compilation happens on their first call).

    Returns
    -------
    tuple of numba dispatchers
        ``rhs(s, k, p) -> 6-tuple`` (:func:`closed_loop`, jit-compiled) and
        ``batch(x0 (B, 6), k (6-tuple), p (12-tuple), h, steps) -> (B, 6)``.
    """
    from numba import njit, prange

    rhs = njit(inline="always")(closed_loop)

    @njit(inline="always")
    def shifted(s, h, d):
        return (s[0] + h * d[0], s[1] + h * d[1], s[2] + h * d[2], s[3] + h * d[3], s[4] + h * d[4], s[5] + h * d[5])

    @njit(inline="always")
    def rk4_step(s, k, p, h):
        a = rhs(s, k, p)
        b = rhs(shifted(s, 0.5 * h, a), k, p)
        c = rhs(shifted(s, 0.5 * h, b), k, p)
        d = rhs(shifted(s, h, c), k, p)
        w = h / 6.0
        return (
            s[0] + w * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]),
            s[1] + w * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]),
            s[2] + w * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2]),
            s[3] + w * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3]),
            s[4] + w * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4]),
            s[5] + w * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5]),
        )

    @njit(parallel=True)
    def batch(x0, k, p, h, steps):
        out = np.empty_like(x0)
        for r in prange(x0.shape[0]):
            s = (x0[r, 0], x0[r, 1], x0[r, 2], x0[r, 3], x0[r, 4], x0[r, 5])
            for _ in range(steps):
                s = rk4_step(s, k, p, h)
            for i in range(6):
                out[r, i] = s[i]
        return out

    return rhs, batch


def batch_final(
    x0, t_final: float, dt: float, K: Sequence[float], params: Mapping[str, float], *, threads: int | None = None
) -> np.ndarray:
    """Final states of many RK4 runs (step ``dt`` or slightly less), the runs spread over threads by ``prange``.

    Parameters
    ----------
    x0 : array_like, shape (B, 6)
        Initial states.
    t_final : float
        End time, s.
    dt : float
        Largest step, s.
    K : array_like, 6 floats
        The gains of ``F = -K . state``.
    params : mapping
        The plant's parameters by name (:data:`PARAMETER_NAMES`).
    threads : int, optional
        numba threads for this call (default: numba's default, the CPUs available).

    Returns
    -------
    numpy.ndarray, shape (B, 6)
        States at ``t_final`` (NaN or inf where a run overflowed).

    Examples
    --------
    >>> p = dict(M=1, m1=0.2, l1=0.25, L1=0.5, J1=0.004, m2=0.15, l2=0.2, J2=0.002, beta=0.1, b1=0, b2=0, g=9.81)
    >>> batch_final([[0.0] * 6], 1.0, 1e-2, [0.0] * 6, p).tolist()  # doctest: +SKIP
    [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
    """
    import numba

    _, batch = compiled()
    k, p = _tuples(K, params)
    n = steps(t_final, dt)
    x0 = np.ascontiguousarray(x0, dtype=float)
    if x0.ndim != 2 or x0.shape[1] != 6:
        raise ValueError(f"x0 must have shape (B, 6), got {x0.shape}")
    previous = numba.get_num_threads()
    numba.set_num_threads(threads or previous)
    try:
        with np.errstate(all="ignore"):
            return batch(x0, k, p, t_final / n, n)
    finally:
        numba.set_num_threads(previous)
