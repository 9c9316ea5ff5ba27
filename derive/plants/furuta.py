"""The rotary (Furuta) pendulum, as a specification.

``phi`` is the arm angle, right-handed about the upward vertical; ``theta`` the pendulum angle, 0 upright and
pi hanging.  The pendulum's centre of mass is at
``(L_r cos(phi) + l_p sin(theta) sin(phi), L_r sin(phi) - l_p sin(theta) cos(phi), l_p cos(theta))``: the
pendulum swings about the arm's axis, at the arm's end, a distance ``L_r`` from the motor axis.  The pendulum
is a thin rod: inertia ``J_p`` about its centre of mass for axes perpendicular to it, 0 about its own axis.
The arm has inertia ``J_r`` about the motor axis.  Viscous damping ``b_r phidot`` on the arm and
``b_p thetadot`` at the pendulum's joint; the input is the torque ``tau`` on the arm; gravity ``g`` down.

Kinetic energy: the arm's ``J_r phidot^2 / 2``; the pendulum's translation ``m_p |v_cm|^2 / 2``; and its
rotation, ``omega = phidot z + thetadot a`` (z up, a the arm's direction), whose components perpendicular to
the rod are ``thetadot`` (along a) and ``phidot sin(theta)`` (along a x rod): ``J_p (thetadot^2 +
phidot^2 sin(theta)^2) / 2`` (the component along the rod has no inertia).

Defaults: Quanser QUBE-Servo 2 rotary pendulum (Quanser courseware parameter file qube2_rotpen_param.m):
pendulum link 0.024 kg, 0.129 m long (l_p = 0.0645 m, J_p = m_p L_p^2/12), rotary arm 0.085 m
(J_r = 0.095 kg x 0.085^2 / 12 about the motor axis, as that file gives it), damping 0.0015 and
0.0005 N m s/rad.
"""

import sympy as sp

from derive.plants._spec import Parameter, PlantSpec, planar_speed2

phi, theta, phidot, thetadot = sp.symbols("phi theta phidot thetadot", real=True)
m_p, l_p, J_p, L_r, J_r, g = sp.symbols("m_p l_p J_p L_r J_r g", positive=True)
b_r, b_p = sp.symbols("b_r b_p", nonnegative=True)
tau = sp.Symbol("tau", real=True)

_q, _v = (phi, theta), (phidot, thetadot)
_centre = (
    L_r * sp.cos(phi) + l_p * sp.sin(theta) * sp.sin(phi),
    L_r * sp.sin(phi) - l_p * sp.sin(theta) * sp.cos(phi),
    l_p * sp.cos(theta),
)

SPEC = PlantSpec(
    name="furuta",
    summary="rotary (Furuta) pendulum: an arm turned by a motor, a pendulum at its end",
    coordinates=_q,
    velocities=_v,
    angles=(phi, theta),
    parameters=(
        Parameter(m_p, "kg", 0.024, "positive", "pendulum mass"),
        Parameter(l_p, "m", 0.0645, "positive", "pendulum pivot to its centre of mass"),
        Parameter(J_p, "kg m^2", 3.3282e-5, "positive", "pendulum inertia about its centre of mass"),
        Parameter(L_r, "m", 0.085, "positive", "motor axis to the pendulum pivot"),
        Parameter(J_r, "kg m^2", 5.7198e-5, "positive", "arm inertia about the motor axis"),
        Parameter(b_r, "N m s/rad", 0.0015, "nonnegative", "viscous damping of the arm"),
        Parameter(b_p, "N m s/rad", 0.0005, "nonnegative", "viscous damping of the pendulum joint"),
        Parameter(g, "m/s^2", 9.81, "positive", "gravitational acceleration"),
    ),
    kinetic=J_r * phidot**2 / 2
    + m_p * planar_speed2(_centre, _q, _v) / 2
    + J_p * (thetadot**2 + phidot**2 * sp.sin(theta) ** 2) / 2,
    potential=m_p * g * l_p * (sp.cos(theta) - 1),
    dissipation=b_r * phidot**2 / 2 + b_p * thetadot**2 / 2,
    input=tau,
    input_unit="N m",
    input_meaning="the torque on the arm about the motor axis",
    input_force=(tau, 0),
    equilibria={"up": (0, 0), "down": (0, sp.pi)},
    upright="up",
    source="Quanser QUBE-Servo 2 rotary pendulum (courseware parameter file qube2_rotpen_param.m)",
)
