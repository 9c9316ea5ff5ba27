"""The one independent, hand-written model of the plant and law (9), for tests only.

Written from the printed eqs. (1)-(2) and law (9), not from derive/: the mass matrix system
D(q) qddot = r is assembled and solved with numpy.linalg.solve.  It accepts complex states and
forces, so complex-step differentiation gives exact Jacobians.  Every SciPy reference integration
of the suite uses it: the batched numpy forms (:func:`accelerations`, :func:`open_loop`,
:func:`closed_loop`), or, where SciPy calls the right-hand side millions of times, the same
equations in plain floats (:func:`scalar_accelerations`, :func:`scalar_closed_loop`; checked
against the batched forms and against the paper's state-space form eq. (4) in
tests/test_reference_model.py).
"""

import math

import numpy as np


def accelerations(state, force, params):
    """[xddot, thetaddot] from eqs. (1)-(2); state (B, 4), force (B,), params (B, 6)."""
    _, th, xd, thd = np.moveaxis(np.asarray(state), -1, 0)
    M, m, l, g, beta, J = np.moveaxis(np.asarray(params, dtype=float), -1, 0)
    D = np.empty((*np.broadcast(th, M).shape, 2, 2), dtype=np.result_type(state, float))
    D[..., 0, 0] = M + m
    D[..., 0, 1] = D[..., 1, 0] = m * l * np.cos(th)
    D[..., 1, 1] = J + m * l**2
    rhs = np.stack([force - beta * xd + m * l * np.sin(th) * thd**2, m * g * l * np.sin(th) + 0 * th], axis=-1)
    return np.linalg.solve(D, rhs[..., None])[..., 0]


def unified_force(state, gains):
    """Law (9) with x_ref: k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot."""
    x, th, xd, thd = np.moveaxis(np.asarray(state), -1, 0)
    k1, k2, k3, k4, c, x_ref = np.moveaxis(np.asarray(gains, dtype=float), -1, 0)
    return k1 * (x - x_ref) + k2 * np.sin(th) + (k3 - c * thd**2) * xd + k4 * thd


def open_loop(state, force, params):
    state = np.asarray(state)
    return np.concatenate([state[..., 2:4], accelerations(state, force, params)], axis=-1)


def closed_loop(state, gains, params):
    return open_loop(state, unified_force(state, gains), params)


def open_loop_jacobians(state, params, h=1e-30):
    """``(A, B)``: d(open_loop)/d(state) (4, 4) and d(open_loop)/dF (4,) at ``state`` and F = 0, by complex step."""
    state = np.asarray(state, dtype=float)
    params = np.asarray(params, dtype=float)
    columns = []
    for j in range(4):
        step = np.zeros(4, dtype=complex)
        step[j] = 1j * h
        columns.append(open_loop((state + step)[None], np.zeros(1), params[None])[0].imag / h)
    B = open_loop(state[None].astype(complex), np.array([1j * h]), params[None])[0].imag / h
    return np.stack(columns, axis=-1), B


def closed_loop_jacobian(state, gains, params, h=1e-30):
    """Complex-step Jacobian of :func:`closed_loop`: exact to rounding, no subtraction error."""
    state = np.asarray(state, dtype=float)
    columns = []
    for j in range(4):
        step = np.zeros(4, dtype=complex)
        step[j] = 1j * h
        columns.append(closed_loop(state + step, gains, params).imag / h)
    return np.stack(columns, axis=-1)


def energy(state, params):
    """T + m g l (cos(theta) - 1) with the pendulum centre of mass at (x + l sin, l cos)."""
    _, th, xd, thd = np.moveaxis(np.asarray(state), -1, 0)
    M, m, l, g, _, J = np.moveaxis(np.asarray(params, dtype=float), -1, 0)
    vx, vy = xd + l * np.cos(th) * thd, -l * np.sin(th) * thd
    return 0.5 * M * xd**2 + 0.5 * m * (vx**2 + vy**2) + 0.5 * J * thd**2 + m * g * l * (np.cos(th) - 1)


def random_params(rng, n):
    """Plausible plants: masses 0.1-5 kg, l 0.05-2 m, g 1-20, beta 0-1, J 0-m l^2."""
    M = rng.uniform(0.1, 5, n)
    m = rng.uniform(0.1, 5, n)
    l = rng.uniform(0.05, 2, n)
    return np.column_stack([M, m, l, rng.uniform(1, 20, n), rng.uniform(0, 1, n), rng.uniform(0, 1, n) * m * l**2])


def random_states(rng, n):
    return np.column_stack(
        [rng.uniform(-3, 3, n), rng.uniform(-2 * np.pi, 2 * np.pi, n), rng.uniform(-5, 5, n), rng.uniform(-10, 10, n)]
    )


def random_gains(rng, n):
    return np.column_stack(
        [
            rng.uniform(0, 10, n),
            rng.uniform(0, 300, n),
            rng.uniform(0, 20, n),
            rng.uniform(0, 100, n),
            rng.uniform(0, 5, n),
            rng.uniform(-3, 3, n),
        ]
    )


def scalar_accelerations(state, force, params):
    """[xddot, thetaddot] of eqs. (1)-(2) for one state, in plain floats: :func:`accelerations` for SciPy's loops.

    ``params`` is (M, m, l, g, beta, J), best as a tuple of floats.
    """
    _, th, xd, thd = _floats(state)
    return list(_accelerations(th, xd, thd, force, params))


def scalar_force_for_cart_acceleration(state, xddot, params, h=1e-30):
    """The F for which eqs. (1)-(2) give the cart acceleration ``xddot`` (partial feedback linearisation).

    One state, plain floats.  The accelerations are affine in F, so F = (xddot - a(0)) / a', with a(0)
    the cart acceleration at F = 0 and the slope a' by complex step (exact: no second model of eq. (1)).
    """
    _, th, xd, thd = _floats(state)
    free = _accelerations(th, xd, thd, 0.0, params)[0]
    slope = _accelerations(th, xd, thd, 1j * h, params)[0].imag / h
    return (xddot - free) / slope


def scalar_closed_loop(params, gains, u_max=None):
    """``f(t, s)`` of one run for ``scipy.integrate.solve_ivp``: eqs. (1)-(2) under law (9), in plain floats.

    The same equations as :func:`closed_loop` (tests/test_reference_model.py checks them against it),
    written for one state at a time, since SciPy's long runs call it millions of times; the force
    clipped to ``+-u_max`` if given (np.clip of one number).
    """
    plant = tuple(float(v) for v in params)
    k1, k2, k3, k4, c, x_ref = (float(v) for v in gains)

    def f(_t, s):
        x, th, xd, thd = _floats(s)
        u = k1 * (x - x_ref) + k2 * math.sin(th) + (k3 - c * thd * thd) * xd + k4 * thd
        if u_max is not None:
            u = min(max(u, -u_max), u_max)
        return [xd, thd, *_accelerations(th, xd, thd, u, plant)]

    return f


def _floats(state):
    """Python floats: arithmetic on them is ~3x faster than on numpy scalars, to the same bits."""
    return state.tolist() if isinstance(state, np.ndarray) else state


def _accelerations(th, xd, thd, force, params):
    M, m, l, g, beta, J = params
    # D qddot = r with D = [[M + m, m l cos], [m l cos, J + m l^2]]
    sin, cos = math.sin(th), math.cos(th)
    d11, d12, d22 = M + m, m * l * cos, J + m * l * l
    r1 = force - beta * xd + m * l * sin * thd * thd
    r2 = m * g * l * sin
    det = d11 * d22 - d12 * d12
    return (d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det
