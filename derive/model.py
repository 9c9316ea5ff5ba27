"""The cart-pole model: Lagrangian, Euler-Lagrange equations, matrix form, state space.

Geometry (Fig. 1): the cart is at ``x``; the pendulum's centre of mass is at
distance ``l`` from the pivot, at angle ``theta`` from the upward vertical, so
it sits at ``(x + l sin(theta), l cos(theta))``.  ``J`` is the pendulum's moment
of inertia about its centre of mass; cart friction ``beta xdot`` enters as a
dissipative generalised force (a Rayleigh function ``beta xdot**2 / 2``).
"""

from functools import cache

import sympy as sp

from derive.symbols import J_ROD, F, J, M, beta, g, l, m, t, theta, thetadot, x, xdot

# Generalised coordinates as functions of time, used only to form d/dt (dL/dqdot).
_q_t = sp.Matrix([sp.Function("x", real=True)(t), sp.Function("theta", real=True)(t)])
_qd_t = _q_t.diff(t)
_qdd_t = _qd_t.diff(t)

q = sp.Matrix([x, theta])
qdot = sp.Matrix([xdot, thetadot])
xddot, thetaddot = sp.symbols("xddot thetaddot", real=True)
qddot = sp.Matrix([xddot, thetaddot])


_S, _C = sp.symbols("S C", real=True)


def trig_cancel(expr: sp.Expr) -> sp.Expr:
    """Put ``expr`` over one denominator, reducing powers of cos(theta) with sin^2 + cos^2 = 1.

    Much faster than ``sp.simplify`` on these rational-trigonometric forms, and
    it keeps only sin(theta) and cos(theta) (no double angles), which reads more
    like eqs. (1)-(4).  Returns 0 exactly when ``expr`` is identically zero.
    """
    poly_form = sp.cancel(sp.expand_trig(expr).subs({sp.sin(theta): _S, sp.cos(theta): _C}))
    num, den = sp.fraction(poly_form)
    reduce = lambda e: sp.reduced(sp.expand(e), [_C**2 + _S**2 - 1], _C, _S)[1]  # noqa: E731
    result = sp.factor(sp.cancel(reduce(num) / reduce(den)))
    return result.subs({_S: sp.sin(theta), _C: sp.cos(theta)})


def _to_symbols(expr: sp.Expr) -> sp.Expr:
    """Replace x(t), theta(t) and their derivatives by plain symbols."""
    for functions, symbols in ((_qdd_t, qddot), (_qd_t, qdot), (_q_t, q)):  # highest derivative first
        expr = expr.subs(dict(zip(functions, symbols, strict=True)))
    return expr


def _to_time_functions(expr: sp.Expr) -> sp.Expr:
    return expr.subs(dict(zip(qdot, _qd_t, strict=True))).subs(dict(zip(q, _q_t, strict=True)))


def kinetic_energy() -> sp.Expr:
    """T = 1/2 M xdot^2 + 1/2 m |v_pendulum|^2 + 1/2 J thetadot^2."""
    px = x + l * sp.sin(theta)
    py = l * sp.cos(theta)
    vx = sp.diff(_to_time_functions(px), t)
    vy = sp.diff(_to_time_functions(py), t)
    T = M * xdot**2 / 2 + m * _to_symbols(vx**2 + vy**2) / 2 + J * thetadot**2 / 2
    return sp.expand(sp.trigsimp(sp.expand(T)))


def potential_energy() -> sp.Expr:
    """P(theta) = m g l (cos(theta) - 1), zero upright (Section II-A)."""
    return m * g * l * (sp.cos(theta) - 1)


def lagrangian() -> sp.Expr:
    return kinetic_energy() - potential_energy()


def rayleigh_dissipation() -> sp.Expr:
    """Cart friction beta xdot^2 / 2: the generalised friction force is -dR/dqdot."""
    return beta * xdot**2 / 2


@cache
def euler_lagrange() -> sp.Matrix:
    """Residuals of eqs. (1)-(2): d/dt dL/dqdot - dL/dq + dR/dqdot - [F, 0] = 0."""
    L = lagrangian()
    rows = []
    for qi, qdi, Fi in zip(q, qdot, (F, 0), strict=True):
        dL_dqd = _to_time_functions(sp.diff(L, qdi))
        residual = _to_symbols(sp.diff(dL_dqd, t)) - sp.diff(L, qi)
        rows.append(sp.expand(residual + sp.diff(rayleigh_dissipation(), qdi) - Fi))
    return sp.Matrix(rows)


@cache
def matrix_form() -> dict[str, sp.Matrix]:
    """Eq. (3): D(q) qddot + C(q, qdot) qdot + R qdot + v(q) = f.

    ``D`` is the Hessian of T in qdot, ``C`` is built from the Christoffel
    symbols of D, ``R`` is the Hessian of the Rayleigh function, ``v`` the
    gradient of the potential, ``f`` the generalised input force.
    """
    T = kinetic_energy()
    D = sp.hessian(T, qdot)
    n = len(q)
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k])) * qdot[i] / 2
                for i in range(n)
            )
    R = sp.hessian(rayleigh_dissipation(), qdot)
    v = sp.Matrix([sp.diff(potential_energy(), qi) for qi in q])
    f = sp.Matrix([F, 0])
    return {"D": sp.simplify(D), "C": sp.simplify(C), "R": R, "v": v, "f": f}


@cache
def accelerations() -> sp.Matrix:
    """[xddot, thetaddot] solved from eq. (3) for general J and beta."""
    mf = matrix_form()
    rhs = mf["f"] - (mf["C"] + mf["R"]) * qdot - mf["v"]
    return mf["D"].LUsolve(rhs).applyfunc(trig_cancel)


@cache
def state_space() -> sp.Matrix:
    """Open-loop state derivative [xdot, thetadot, xddot, thetaddot] as a function of (state, F)."""
    acc = accelerations()
    return sp.Matrix([xdot, thetadot, acc[0], acc[1]])


def drift_and_input() -> tuple[sp.Matrix, sp.Matrix]:
    """Split eq. (4) into f0(x) + b(x) u, for general J."""
    f = state_space()
    b = f.diff(F).applyfunc(trig_cancel)
    f0 = f.subs(F, 0).applyfunc(trig_cancel)
    return f0, b


def paper_state_space() -> tuple[sp.Matrix, sp.Matrix]:
    """Eq. (4) exactly as printed in the paper (J = m l^2/3, a = 1/(M + m)).

    Returned as (drift, input) so it can be held term by term against
    :func:`drift_and_input`.  Transcribed, not derived: this is what is tested.
    """
    a = 1 / (M + m)
    x2, x3, x4 = theta, xdot, thetadot
    den3 = sp.Rational(4, 3) - a * m * sp.cos(x2) ** 2
    den4 = sp.Rational(4, 3) * l - l * a * m * sp.cos(x2) ** 2
    drift = sp.Matrix(
        [
            x3,
            x4,
            a * (sp.Rational(4, 3) * m * l * x4**2 * sp.sin(x2) - m * g * sp.sin(2 * x2) / 2 - beta * x3) / den3,
            (g * sp.sin(x2) - l * a * m * x4**2 * sp.sin(2 * x2) / 2 + a * beta * x3 * sp.cos(x2)) / den4,
        ]
    )
    inp = sp.Matrix([0, 0, sp.Rational(4, 3) * a / den3, -a * sp.cos(x2) / den4])
    return drift, inp


def with_rod_inertia(expr):
    """Substitute the paper's J = m l^2 / 3 (Section II-B)."""
    return expr.subs(J, J_ROD)


def energy() -> sp.Expr:
    """Total energy E = T + P, with P = m g l (cos(theta) - 1)."""
    return kinetic_energy() + potential_energy()


def energy_rate() -> sp.Expr:
    """dE/dt along the open-loop flow with input F, simplified."""
    E = energy()
    state = sp.Matrix([x, theta, xdot, thetadot])
    grad = sp.Matrix([E]).jacobian(state)
    return trig_cancel((grad * state_space())[0])
