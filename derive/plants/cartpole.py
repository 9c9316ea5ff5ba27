"""The inverted pendulum on a cart of the paper (Section II, Fig. 1), as a specification.

The cart is at ``x``; the pendulum's centre of mass is at distance ``l`` from the pivot, at angle ``theta``
from the upward vertical, at ``(x + l sin(theta), l cos(theta))``; ``J`` is its moment of inertia about the
centre of mass.  Cart friction ``beta xdot``; the force ``F`` acts on the cart.  The potential is zero upright.
The same plant as derive/model.py's CART_POLE (the paper pipeline's), which the tests hold it against.
"""

import sympy as sp

from derive.plants._spec import Parameter, PlantSpec, planar_speed2

x, theta, xdot, thetadot = sp.symbols("x theta xdot thetadot", real=True)
M, m, l, g = sp.symbols("M m l g", positive=True)
beta, J = sp.symbols("beta J", nonnegative=True)
F = sp.Symbol("F", real=True)

_q, _v = (x, theta), (xdot, thetadot)

SPEC = PlantSpec(
    name="cartpole",
    summary="inverted pendulum on a cart (the paper's plant)",
    coordinates=_q,
    velocities=_v,
    angles=(theta,),
    parameters=(
        Parameter(M, "kg", 1.0, "positive", "cart mass"),
        Parameter(m, "kg", 1.0, "positive", "pendulum mass"),
        Parameter(l, "m", 0.3, "positive", "pivot to the pendulum's centre of mass"),
        Parameter(g, "m/s^2", 9.81, "positive", "gravitational acceleration"),
        Parameter(beta, "N s/m", 1e-4, "nonnegative", "viscous friction of the cart"),
        Parameter(J, "kg m^2", 0.03, "nonnegative", "pendulum inertia about its centre of mass (m l^2/3)"),
    ),
    kinetic=M * xdot**2 / 2
    + m * planar_speed2((x + l * sp.sin(theta), l * sp.cos(theta)), _q, _v) / 2
    + J * thetadot**2 / 2,
    potential=m * g * l * (sp.cos(theta) - 1),
    dissipation=beta * xdot**2 / 2,
    input=F,
    input_unit="N",
    input_meaning="the force on the cart",
    input_force=(F, 0),
    equilibria={"up": (0, 0), "down": (0, sp.pi)},
    upright="up",
    source="Papadopoulos & Alexandridis, Section IV (M = m = 1 kg, l = 0.3 m, beta = 1e-4 N s/m, J = m l^2/3)",
)
