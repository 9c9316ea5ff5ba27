"""The plant, given by what defines it, and what follows from it: eqs. (1)-(4) and the energy.

Geometry (Fig. 1): the cart is at ``x``; the pendulum's centre of mass is at
distance ``l`` from the pivot, at angle ``theta`` from the upward vertical, so
it sits at ``(x + l sin(theta), l cos(theta))``.  ``J`` is the pendulum's moment
of inertia about its centre of mass; cart friction ``beta xdot`` enters as a
dissipative generalised force (a Rayleigh function ``beta xdot**2 / 2``); the
force ``F`` acts on the cart coordinate.

:data:`CART_POLE` is that specification (coordinates, kinetic and potential
energy, Rayleigh dissipation, where the input acts).  Every function below
derives from a :class:`Plant`; the Euler-Lagrange equations, the matrix form
of eq. (3), the state space and the energy rate follow from it.
"""

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derive.symbols import J_ROD, F, J, M, beta, g, l, m, t, theta, thetadot, x, xdot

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


@dataclass(frozen=True)
class Plant:
    """A mechanical plant: generalised coordinates, energies, dissipation and input.

    ``kinetic`` and ``potential`` are expressions in the coordinates and
    velocities; ``dissipation`` is a Rayleigh function (its gradient in the
    velocities is the friction force); ``input_force`` is the generalised
    force of the input ``u`` on each coordinate.
    """

    coordinates: tuple[sp.Symbol, ...]
    velocities: tuple[sp.Symbol, ...]
    accelerations: tuple[sp.Symbol, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    dissipation: sp.Expr
    input: sp.Symbol
    input_force: tuple[sp.Expr, ...]

    @property
    def q(self) -> sp.Matrix:
        return sp.Matrix(self.coordinates)

    @property
    def qdot(self) -> sp.Matrix:
        return sp.Matrix(self.velocities)

    @property
    def qddot(self) -> sp.Matrix:
        return sp.Matrix(self.accelerations)

    @property
    def state(self) -> tuple[sp.Symbol, ...]:
        return self.coordinates + self.velocities


def _cart_pole_kinetic_energy() -> sp.Expr:
    """T = 1/2 M xdot^2 + 1/2 m |v_pendulum|^2 + 1/2 J thetadot^2, from the centre-of-mass position."""
    x_t, theta_t = sp.Function("x", real=True)(t), sp.Function("theta", real=True)(t)
    px, py = x_t + l * sp.sin(theta_t), l * sp.cos(theta_t)
    speed2 = sp.diff(px, t) ** 2 + sp.diff(py, t) ** 2
    speed2 = speed2.subs({sp.diff(x_t, t): xdot, sp.diff(theta_t, t): thetadot}).subs({x_t: x, theta_t: theta})
    T = M * xdot**2 / 2 + m * speed2 / 2 + J * thetadot**2 / 2
    return sp.expand(sp.trigsimp(sp.expand(T)))


xddot, thetaddot = sp.symbols("xddot thetaddot", real=True)

#: The cart-pole of Section II: potential m g l (cos(theta) - 1), zero upright; friction beta xdot^2 / 2;
#: the force F acts on x.
CART_POLE = Plant(
    coordinates=(x, theta),
    velocities=(xdot, thetadot),
    accelerations=(xddot, thetaddot),
    kinetic=_cart_pole_kinetic_energy(),
    potential=m * g * l * (sp.cos(theta) - 1),
    dissipation=beta * xdot**2 / 2,
    input=F,
    input_force=(F, 0),
)

q, qdot, qddot = CART_POLE.q, CART_POLE.qdot, CART_POLE.qddot


def kinetic_energy(plant: Plant = CART_POLE) -> sp.Expr:
    return plant.kinetic


def potential_energy(plant: Plant = CART_POLE) -> sp.Expr:
    """P(theta) = m g l (cos(theta) - 1) for the cart-pole, zero upright (Section II-A)."""
    return plant.potential


def lagrangian(plant: Plant = CART_POLE) -> sp.Expr:
    return plant.kinetic - plant.potential


@cache
def euler_lagrange(plant: Plant = CART_POLE) -> sp.Matrix:
    """Residuals of eqs. (1)-(2): d/dt dL/dqdot - dL/dq + dR/dqdot - Q(u) = 0."""
    L = lagrangian(plant)
    states = plant.coordinates + plant.velocities
    # d/dt of a function of (q, qdot): the chain rule with qdot' = qddot.
    rates = plant.velocities + plant.accelerations

    def ddt(expr):
        return sum((sp.diff(expr, s) * r for s, r in zip(states, rates, strict=True)), sp.Integer(0))

    rows = []
    for qi, qdi, Qi in zip(plant.coordinates, plant.velocities, plant.input_force, strict=True):
        residual = ddt(sp.diff(L, qdi)) - sp.diff(L, qi) + sp.diff(plant.dissipation, qdi) - Qi
        rows.append(sp.expand(residual))
    return sp.Matrix(rows)


@cache
def matrix_form(plant: Plant = CART_POLE) -> dict[str, sp.Matrix]:
    """Eq. (3): D(q) qddot + C(q, qdot) qdot + R qdot + v(q) = f.

    ``D`` is the Hessian of T in qdot, ``C`` is built from the Christoffel
    symbols of D, ``R`` is the Hessian of the Rayleigh function, ``v`` the
    gradient of the potential, ``f`` the generalised input force.
    """
    qv, qd = plant.q, plant.qdot
    D = sp.hessian(plant.kinetic, qd)
    n = len(qv)
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                (sp.diff(D[k, j], qv[i]) + sp.diff(D[k, i], qv[j]) - sp.diff(D[i, j], qv[k])) * qd[i] / 2
                for i in range(n)
            )
    R = sp.hessian(plant.dissipation, qd)
    v = sp.Matrix([sp.diff(plant.potential, qi) for qi in qv])
    f = sp.Matrix(plant.input_force)
    return {"D": sp.simplify(D), "C": sp.simplify(C), "R": R, "v": v, "f": f}


@cache
def accelerations(plant: Plant = CART_POLE) -> sp.Matrix:
    """[xddot, thetaddot] solved from eq. (3) for general J and beta."""
    mf = matrix_form(plant)
    rhs = mf["f"] - (mf["C"] + mf["R"]) * plant.qdot - mf["v"]
    return mf["D"].LUsolve(rhs).applyfunc(trig_cancel)


@cache
def state_space(plant: Plant = CART_POLE) -> sp.Matrix:
    """Open-loop state derivative [qdot, qddot] as a function of (state, u): eq. (4) for general J and beta."""
    return sp.Matrix([*plant.velocities, *accelerations(plant)])


def drift_and_input(plant: Plant = CART_POLE) -> tuple[sp.Matrix, sp.Matrix]:
    """Split eq. (4) into f0(x) + b(x) u, for general J."""
    f = state_space(plant)
    b = f.diff(plant.input).applyfunc(trig_cancel)
    f0 = f.subs(plant.input, 0).applyfunc(trig_cancel)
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


def energy(plant: Plant = CART_POLE) -> sp.Expr:
    """Total energy E = T + P, with P = m g l (cos(theta) - 1)."""
    return plant.kinetic + plant.potential


def energy_rate(plant: Plant = CART_POLE) -> sp.Expr:
    """dE/dt along the open-loop flow with input u, simplified."""
    grad = sp.Matrix([energy(plant)]).jacobian(sp.Matrix(plant.state))
    return trig_cancel((grad * state_space(plant))[0])


#: Open-loop equilibria at rest with u = 0: upright and hanging (any cart position).
OPEN_LOOP_EQUILIBRIA = {"up": {theta: 0, xdot: 0, thetadot: 0}, "down": {theta: sp.pi, xdot: 0, thetadot: 0}}


@cache
def open_loop_linearization(which: str, plant: Plant = CART_POLE) -> tuple[sp.Matrix, sp.Matrix]:
    """A = df/dstate and B = df/du of eq. (4) at the upright or hanging equilibrium, u = 0."""
    f = state_space(plant)
    point = {**OPEN_LOOP_EQUILIBRIA[which], plant.input: 0}
    A = sp.simplify(f.jacobian(sp.Matrix(plant.state)).subs(point))
    B = sp.simplify(f.diff(plant.input).subs(point))
    return A, B
