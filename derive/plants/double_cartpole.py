"""The double inverted pendulum on a cart, as a specification.

The angles are absolute, from the upward vertical, in the cart-pole's sense.  Link 1's centre of mass is at
``(x + l1 sin(theta1), l1 cos(theta1))`` and the joint at ``(x + L1 sin(theta1), L1 cos(theta1))``; link 2's
centre of mass is at ``joint + (l2 sin(theta2), l2 cos(theta2))``.  ``J1`` and ``J2`` are the links'
inertias about their centres of mass.  Dissipation ``beta xdot^2/2 + b1 theta1dot^2/2 +
b2 (theta2dot - theta1dot)^2/2``; the force ``F`` acts on the cart; gravity ``g`` down.  The potential is
zero with both links up.

Defaults: illustrative lab-scale values, not a published rig (a 1 kg cart;
two uniform rods, 0.5 m and 0.4 m, of 0.2 kg and 0.15 kg, J = m L^2/12 about their centres).
"""

import sympy as sp

from derive.plants._spec import Parameter, PlantSpec, planar_speed2

x, theta1, theta2, xdot, theta1dot, theta2dot = sp.symbols("x theta1 theta2 xdot theta1dot theta2dot", real=True)
M, m1, l1, L1, J1, m2, l2, J2, g = sp.symbols("M m1 l1 L1 J1 m2 l2 J2 g", positive=True)
beta, b1, b2 = sp.symbols("beta b1 b2", nonnegative=True)
F = sp.Symbol("F", real=True)

_q, _v = (x, theta1, theta2), (xdot, theta1dot, theta2dot)
_joint = (x + L1 * sp.sin(theta1), L1 * sp.cos(theta1))
_link1 = (x + l1 * sp.sin(theta1), l1 * sp.cos(theta1))
_link2 = (_joint[0] + l2 * sp.sin(theta2), _joint[1] + l2 * sp.cos(theta2))

SPEC = PlantSpec(
    name="double_cartpole",
    summary="double inverted pendulum on a cart",
    coordinates=_q,
    velocities=_v,
    angles=(theta1, theta2),
    parameters=(
        Parameter(M, "kg", 1.0, "positive", "cart mass"),
        Parameter(m1, "kg", 0.2, "positive", "link 1 mass"),
        Parameter(l1, "m", 0.25, "positive", "cart pivot to link 1's centre of mass"),
        Parameter(L1, "m", 0.5, "positive", "cart pivot to the joint"),
        Parameter(J1, "kg m^2", 0.2 * 0.5**2 / 12, "positive", "link 1 inertia about its centre of mass"),
        Parameter(m2, "kg", 0.15, "positive", "link 2 mass"),
        Parameter(l2, "m", 0.2, "positive", "joint to link 2's centre of mass"),
        Parameter(J2, "kg m^2", 0.15 * 0.4**2 / 12, "positive", "link 2 inertia about its centre of mass"),
        Parameter(beta, "N s/m", 0.1, "nonnegative", "viscous friction of the cart"),
        Parameter(b1, "N m s/rad", 1e-4, "nonnegative", "viscous damping of the cart pivot"),
        Parameter(b2, "N m s/rad", 1e-4, "nonnegative", "viscous damping of the joint"),
        Parameter(g, "m/s^2", 9.81, "positive", "gravitational acceleration"),
    ),
    kinetic=M * xdot**2 / 2
    + m1 * planar_speed2(_link1, _q, _v) / 2
    + m2 * planar_speed2(_link2, _q, _v) / 2
    + J1 * theta1dot**2 / 2
    + J2 * theta2dot**2 / 2,
    potential=m1 * g * (_link1[1] - l1) + m2 * g * (_link2[1] - L1 - l2),
    dissipation=beta * xdot**2 / 2 + b1 * theta1dot**2 / 2 + b2 * (theta2dot - theta1dot) ** 2 / 2,
    input=F,
    input_unit="N",
    input_meaning="the force on the cart",
    input_force=(F, 0, 0),
    equilibria={"up": (0, 0, 0), "down": (0, sp.pi, sp.pi), "up_down": (0, 0, sp.pi), "down_up": (0, sp.pi, 0)},
    upright="up",
    source="illustrative lab-scale values (uniform rods; no single published rig)",
)
