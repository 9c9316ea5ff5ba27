"""Independent reference models of the Furuta pendulum and the double cart-pole.

Both plants are derived here from scratch with :mod:`sympy.physics.mechanics` (reference frames, points, rigid
bodies, :class:`~sympy.physics.mechanics.LagrangesMethod`), from the conventions below only; nothing is taken from
``derive/``, ``generated/`` or ``pendulum/``, so tests may compare those derivations against this one.

Furuta (rotary) pendulum, state ``[phi, theta, phidot, thetadot]``, input the arm torque ``tau`` (N m):

* ``phi`` is the arm angle, right-handed about the upward vertical ``z``; the arm points along ``(cos phi, sin phi, 0)``
  and has inertia ``J_r`` about ``z`` (its mass appears nowhere else).
* ``theta`` is the pendulum angle (0 upright, pi hanging) about the horizontal pivot axis along the arm; the
  pendulum frame has angular velocity ``phidot z + thetadot a`` (``a`` the arm direction), so the rod direction is
  ``(sin theta sin phi, -sin theta cos phi, cos theta)`` and the centre of mass, at ``l_p`` from the pivot at the arm
  tip ``L_r a``, is ``(L_r cos phi + l_p sin theta sin phi, L_r sin phi - l_p sin theta cos phi, l_p cos theta)``.
* the pendulum is a thin rod of mass ``m_p``: inertia ``J_p`` about its centre of mass perpendicular to the rod, 0
  about it.  Gravity ``g`` points down, ``V = m_p g z_cm`` (zero at the pivot height).
* Rayleigh dissipation ``R = b_r phidot^2/2 + b_p thetadot^2/2``.

Double cart-pole, planar (``x`` horizontal, ``y`` up), state ``[x, theta1, theta2, xdot, theta1dot, theta2dot]``,
input the cart force ``F`` (N):

* ``theta1``, ``theta2`` are absolute angles from the upward vertical, positive towards ``+x``: link ``i`` points
  along ``(sin theta_i, cos theta_i)``; link 1's centre of mass is at ``(x + l1 sin theta1, l1 cos theta1)``, the
  joint at ``(x + L1 sin theta1, L1 cos theta1)`` and link 2's centre of mass at the joint plus ``l2`` along link 2.
* masses ``M`` (cart), ``m1``, ``m2``; inertias ``J1``, ``J2`` about the links' centres of mass.  ``V = g (m1 y1 +
  m2 y2)`` (zero at the track level).
* Rayleigh dissipation ``R = beta xdot^2/2 + b1 theta1dot^2/2 + b2 (theta2dot - theta1dot)^2/2``.

The input and the damping enter :class:`~sympy.physics.mechanics.LagrangesMethod` as physical forces and torques:
the Furuta arm carries ``(tau - b_r phidot) z`` and the pivot the pair ``-/+ b_p thetadot a`` on pendulum/arm; the cart
carries ``(F - beta xdot) x``, joint 1 the torque ``-b1 omega_1`` on link 1 (the cart does not rotate), and joint 2
``-b2 (omega_2 - omega_1)`` on link 2 with the reaction on link 1 (``omega_i = -thetaidot z``).  The self-check
(``python tests/reference_plants.py``) verifies that the generalised forces these produce (the difference between the
equations with and without the force list) equal ``-dR/dqdot`` plus the input, that the built positions match the
formulas above, that the upright rest state is an equilibrium, that undamped, unforced motion conserves energy and
that ``dE/dt = u qdot_input - 2 R`` with damping.  The right-hand sides solve ``M(q) qddot = f(q, qdot, u)``
numerically at each call.

Reference values (also printed by the self-check; agree with a plain-sympy hand derivation to ~1e-14):

* ``furuta_rhs([0.3, 2.0, -0.5, 1.2], 0.05, p)`` with ``m_p=0.024, l_p=0.0645, J_p=3.33e-5, L_r=0.085,
  J_r=5.72e-5, b_r=0.0015, b_p=0.0005, g=9.81`` is ``[-0.5, 1.2, 141.718329513385, 40.82640084137]``.
* ``double_cartpole_rhs([0.1, 0.2, -0.3, 0.4, -0.5, 0.6], 1.5, p)`` with ``M=1, m1=0.5, l1=0.25, L1=0.5, J1=0.01,
  m2=0.4, l2=0.2, J2=0.008, beta=0.1, b1=0.01, b2=0.02, g=9.81`` is
  ``[0.4, -0.5, 0.6, -0.067409204772, 11.476651918571, -26.951937861042]``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, Point, ReferenceFrame, RigidBody, dynamicsymbols, inertia

FURUTA_STATE = ("phi", "theta", "phidot", "thetadot")
FURUTA_PARAMS = ("m_p", "l_p", "J_p", "L_r", "J_r", "b_r", "b_p", "g")
DOUBLE_STATE = ("x", "theta1", "theta2", "xdot", "theta1dot", "theta2dot")
DOUBLE_PARAMS = ("M", "m1", "l1", "L1", "J1", "m2", "l2", "J2", "beta", "b1", "b2", "g")


def _furuta_system() -> dict:
    """Symbolic Furuta model: Lagrangian, force list, energy, Rayleigh function, consistency checks."""
    phi, theta = dynamicsymbols("phi theta")
    phid, thetad = dynamicsymbols("phi theta", 1)
    m_p, l_p, J_p, L_r, J_r, b_r, b_p, g = sp.symbols(FURUTA_PARAMS)
    tau = sp.Symbol("tau")
    N = ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (phi, N.z))  # arm: A.x is the arm direction
    B = A.orientnew("B", "Axis", (theta, A.x))  # pendulum: B.z is the rod direction, w_B = phid N.z + thetad A.x
    O = Point("O")
    O.set_vel(N, 0)
    arm = RigidBody("arm", O, A, 0, (inertia(A, 0, 0, J_r), O))
    cm = O.locatenew("P", L_r * A.x + l_p * B.z)
    cm.v2pt_theory(O, N, B)
    rod = RigidBody("rod", cm, B, m_p, (inertia(B, J_p, J_p, 0), cm))
    rod.potential_energy = m_p * g * cm.pos_from(O).dot(N.z)
    kinetic = arm.kinetic_energy(N) + rod.kinetic_energy(N)
    forces = [(A, (tau - b_r * phid) * N.z + b_p * thetad * A.x), (B, -b_p * thetad * A.x)]
    return {
        "q": [phi, theta],
        "L": kinetic - rod.potential_energy,
        "E": kinetic + rod.potential_energy,
        "R": (b_r * phid**2 + b_p * thetad**2) / 2,
        "input": [tau, 0],
        "forces": forces,
        "frame": N,
        "params": [m_p, l_p, J_p, L_r, J_r, b_r, b_p, g],
        "u": tau,
        # Must vanish: built CoM minus the stated formula; pendulum angular velocity minus (phid z + thetad a).
        "checks": [
            cm.pos_from(O)
            - (L_r * sp.cos(phi) + l_p * sp.sin(theta) * sp.sin(phi)) * N.x
            - (L_r * sp.sin(phi) - l_p * sp.sin(theta) * sp.cos(phi)) * N.y
            - l_p * sp.cos(theta) * N.z,
            B.ang_vel_in(N) - (phid * N.z + thetad * A.x),
        ],
    }


def _double_system() -> dict:
    """Symbolic double cart-pole: Lagrangian, force list, energy, Rayleigh function, consistency checks."""
    x, th1, th2 = dynamicsymbols("x theta1 theta2")
    xd, th1d, th2d = dynamicsymbols("x theta1 theta2", 1)
    M, m1, l1, L1, J1, m2, l2, J2, beta, b1, b2, g = sp.symbols(DOUBLE_PARAMS)
    F = sp.Symbol("F")
    N = ReferenceFrame("N")
    # Rotating about N.z by -theta takes N.y to (sin theta, cos theta): link i points along its frame's y axis.
    K1 = N.orientnew("K1", "Axis", (-th1, N.z))
    K2 = N.orientnew("K2", "Axis", (-th2, N.z))
    O = Point("O")
    O.set_vel(N, 0)
    cart = O.locatenew("C", x * N.x)
    cart.set_vel(N, xd * N.x)
    c1 = cart.locatenew("G1", l1 * K1.y)
    joint = cart.locatenew("J", L1 * K1.y)
    c2 = joint.locatenew("G2", l2 * K2.y)
    for point in (c1, joint, c2):
        point.set_vel(N, point.pos_from(O).dt(N))
    bodies = [
        RigidBody("cart", cart, N, M, (inertia(N, 0, 0, 0), cart)),
        RigidBody("link1", c1, K1, m1, (inertia(K1, 0, 0, J1), c1)),
        RigidBody("link2", c2, K2, m2, (inertia(K2, 0, 0, J2), c2)),
    ]
    potential = g * (m1 * c1.pos_from(O).dot(N.y) + m2 * c2.pos_from(O).dot(N.y))
    kinetic = sum(body.kinetic_energy(N) for body in bodies)
    w1, w2 = K1.ang_vel_in(N), K2.ang_vel_in(N)
    forces = [(cart, (F - beta * xd) * N.x), (K1, -b1 * w1 + b2 * (w2 - w1)), (K2, -b2 * (w2 - w1))]
    return {
        "q": [x, th1, th2],
        "L": kinetic - potential,
        "E": kinetic + potential,
        "R": (beta * xd**2 + b1 * th1d**2 + b2 * (th2d - th1d) ** 2) / 2,
        "input": [F, 0, 0],
        "forces": forces,
        "frame": N,
        "params": list(sp.symbols(DOUBLE_PARAMS)),
        "u": F,
        "checks": [
            c1.pos_from(O) - (x + l1 * sp.sin(th1)) * N.x - l1 * sp.cos(th1) * N.y,
            joint.pos_from(O) - (x + L1 * sp.sin(th1)) * N.x - L1 * sp.cos(th1) * N.y,
            c2.pos_from(joint) - l2 * sp.sin(th2) * N.x - l2 * sp.cos(th2) * N.y,
            w1 + th1d * N.z,
            w2 + th2d * N.z,
        ],
    }


def _plain(system: dict, expr: sp.Expr) -> sp.Expr:
    """Replace the dynamic symbols q(t), q'(t) by plain symbols (derivatives first) for lambdify."""
    q = system["q"]
    qd = [qi.diff(dynamicsymbols._t) for qi in q]
    plain_q = sp.symbols([str(qi.func) for qi in q])
    plain_qd = sp.symbols([f"{qi.func}dot" for qi in q])
    return sp.sympify(expr).subs(dict(zip(qd, plain_qd, strict=True))).subs(dict(zip(q, plain_q, strict=True)))


def _arguments(system: dict) -> list:
    names = [str(qi.func) for qi in system["q"]]
    return [*sp.symbols(names), *sp.symbols([f"{n}dot" for n in names]), system["u"], *system["params"]]


def _lagranges(system: dict, with_forces: bool = True) -> LagrangesMethod:
    lm = LagrangesMethod(
        system["L"], system["q"], forcelist=system["forces"] if with_forces else None, frame=system["frame"]
    )
    lm.form_lagranges_equations()
    return lm


def _compile(system: dict) -> tuple[Callable, Callable, Callable]:
    """Lambdify the mass matrix, the forcing vector and the energy of a system (numpy)."""
    lm = _lagranges(system)
    args = _arguments(system)
    mass = sp.lambdify(args, _plain(system, lm.mass_matrix), "numpy")
    forcing = sp.lambdify(args, _plain(system, lm.forcing), "numpy")
    energy = sp.lambdify(args, _plain(system, system["E"]), "numpy")
    return mass, forcing, energy


@functools.cache
def _furuta_functions() -> tuple[Callable, Callable, Callable]:
    return _compile(_furuta_system())


@functools.cache
def _double_functions() -> tuple[Callable, Callable, Callable]:
    return _compile(_double_system())


def _rhs(functions: tuple, names: Sequence[str], state: Sequence[float], u: float, params: Mapping) -> np.ndarray:
    mass, forcing, _ = functions
    args = [*np.asarray(state, dtype=float), float(u), *(float(params[name]) for name in names)]
    qddot = np.linalg.solve(np.asarray(mass(*args), dtype=float), np.asarray(forcing(*args), dtype=float).ravel())
    return np.concatenate([np.asarray(state, dtype=float)[len(qddot) :], qddot])


def furuta_rhs(state: Sequence[float], u: float, params: Mapping[str, float]) -> np.ndarray:
    """State derivative ``[phidot, thetadot, phiddot, thetaddot]`` of the Furuta pendulum.

    Parameters
    ----------
    state : sequence of float
        ``[phi, theta, phidot, thetadot]`` (rad, rad/s).
    u : float
        Arm torque ``tau`` (N m).
    params : mapping
        Values for every name in :data:`FURUTA_PARAMS`.
    """
    return _rhs(_furuta_functions(), FURUTA_PARAMS, state, u, params)


def double_cartpole_rhs(state: Sequence[float], u: float, params: Mapping[str, float]) -> np.ndarray:
    """State derivative ``[xdot, theta1dot, theta2dot, xddot, theta1ddot, theta2ddot]`` of the double cart-pole.

    Parameters
    ----------
    state : sequence of float
        ``[x, theta1, theta2, xdot, theta1dot, theta2dot]`` (m, rad, m/s, rad/s).
    u : float
        Cart force ``F`` (N).
    params : mapping
        Values for every name in :data:`DOUBLE_PARAMS`.
    """
    return _rhs(_double_functions(), DOUBLE_PARAMS, state, u, params)


def furuta_energy(state: Sequence[float], params: Mapping[str, float]) -> float:
    """Total mechanical energy ``T + V`` (J) of the Furuta pendulum, ``V = 0`` with the CoM at the pivot height."""
    args = [*np.asarray(state, dtype=float), 0.0, *(float(params[name]) for name in FURUTA_PARAMS)]
    return float(_furuta_functions()[2](*args))


def double_cartpole_energy(state: Sequence[float], params: Mapping[str, float]) -> float:
    """Total mechanical energy ``T + V`` (J) of the double cart-pole, ``V = 0`` with the CoMs at the track level."""
    args = [*np.asarray(state, dtype=float), 0.0, *(float(params[name]) for name in DOUBLE_PARAMS)]
    return float(_double_functions()[2](*args))


def _self_check() -> None:
    """Symbolic and numeric checks of both models (run ``python tests/reference_plants.py``)."""
    from scipy.integrate import solve_ivp

    furuta = dict(m_p=0.024, l_p=0.0645, J_p=3.33e-5, L_r=0.085, J_r=5.72e-5, b_r=0.0015, b_p=0.0005, g=9.81)
    double = dict(M=1, m1=0.5, l1=0.25, L1=0.5, J1=0.01, m2=0.4, l2=0.2, J2=0.008, beta=0.1, b1=0.01, b2=0.02, g=9.81)
    cases = [
        ("furuta", _furuta_system(), furuta_rhs, furuta_energy, furuta, [0.3, 2.0, -0.5, 1.2], 0.05, ("b_r", "b_p"),
         [0.0, 0.5, 3.0, 0.0]),
        ("double", _double_system(), double_cartpole_rhs, double_cartpole_energy, double,
         [0.1, 0.2, -0.3, 0.4, -0.5, 0.6], 1.5, ("beta", "b1", "b2"), [0.0, 0.5, -0.8, 0.0, 0.0, 0.0]),
    ]  # fmt: skip
    for name, system, rhs, energy, params, point, u, dampers, start in cases:
        frame, n = system["frame"], len(system["q"])
        for vector in system["checks"]:
            assert sp.simplify(vector.to_matrix(frame)) == sp.zeros(3, 1), (name, vector)
        # Generalised forces of the force list = (equations without it) - (equations with it) = input - dR/dqdot.
        generalised = _lagranges(system, with_forces=False).eom - _lagranges(system).eom
        qdots = [qi.diff(dynamicsymbols._t) for qi in system["q"]]
        expected = sp.Matrix(system["input"]) - sp.Matrix([system["R"]]).jacobian(qdots).T
        assert sp.simplify(generalised - expected) == sp.zeros(n, 1), name
        # Upright rest is an equilibrium, wherever the arm / cart is.
        for offset in (0.0, 1.3):
            assert np.allclose(rhs([offset] + [0.0] * (2 * n - 1), 0.0, params), 0.0, atol=1e-12), name
        # Power balance dE/dt = u qdot_input - 2 R at the test point (central difference along the flow).
        f, h = rhs(point, u, params), 1e-6
        dEdt = (energy(np.add(point, h * f), params) - energy(np.subtract(point, h * f), params)) / (2 * h)
        values = dict(zip(_arguments(system), [*point, u, *(params[str(k)] for k in system["params"])], strict=True))
        power = float(_plain(system, u * qdots[0] - 2 * system["R"]).subs(values))
        assert abs(dEdt - power) < 1e-6 * max(1.0, abs(power)), (name, dEdt, power)
        # Undamped, unforced: energy is conserved over 5 s (the double cart-pole start is chaotic: a 1e-9 change of
        # theta2 grows to ~0.5 rad by t = 5 s).
        free = {**params, **dict.fromkeys(dampers, 0.0)}
        sol = solve_ivp(lambda t, y, p=free, r=rhs: r(y, 0.0, p), (0.0, 5.0), start, "DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success, name
        e = np.array([energy(y, free) for y in sol.y.T])
        drift = np.max(np.abs(e - e[0])) / abs(e[0])
        assert drift < 1e-9, (name, drift)
        print(f"{name}: rhs({point}, u={u}) = {np.array2string(f, precision=12)}")
        print(f"{name}: dE/dt = {dEdt:.10g} vs u*qdot - 2R = {power:.10g}; energy drift over 5 s = {drift:.3e}")
    print("reference_plants self-check passed")


if __name__ == "__main__":
    _self_check()
