"""Energy-based swing-up with an LQR catch: the standard alternative to law (9).

Swing-up (Astrom & Furuta, "Swinging up a pendulum by energy control",
Automatica 36(2), 2000), applied to the cart-pole through collocated partial
feedback linearisation (Spong 1994; Tedrake, *Underactuated Robotics*, ch. 3):
the force ``F`` is solved from the Euler-Lagrange equations so that the cart
acceleration is the commanded

    xddot_d = k_E thetadot cos(theta) (E_p - E_up) - k_x (x - x_ref) - k_v xdot

where ``E_p`` is the pendulum's own energy, the plant's energy ``E`` with the
cart at rest (``xdot = 0``): ``E_p = (J + m l^2) thetadot^2 / 2 + m g l
(cos(theta) - 1)``, and ``E_up`` its value upright at rest (0).  Along the
closed loop ``dE_p/dt = -m l thetadot cos(theta) xddot``, so

    d/dt (E_p - E_up) = -m l k_E (thetadot cos(theta))^2 (E_p - E_up)
                        + m l thetadot cos(theta) (k_x (x - x_ref) + k_v xdot),

proved in derive/proofs.py.  With ``k_x = k_v = 0`` ``|E_p - E_up|`` never
increases; the cart terms (needed to start from rest and to bring the cart to
``x_ref``) can raise it.  The total energy ``E`` (cart kinetic energy
included) has no such property even with ``k_x = k_v = 0``: that is why the
law uses ``E_p`` (see derive/README.md).

Catch: the linear-quadratic regulator ``u = -K e`` with
``e = [x - x_ref, wrap(theta), xdot, thetadot]``, ``wrap(theta) =
atan2(sin(theta), cos(theta))`` (the simulators do not wrap theta), takes
over inside the level set ``e^T P e < rho`` of the Riccati solution ``P``.
``K``, ``P`` and ``rho`` are gains of this law: the runtime computes them with
python-control (``pendulum.EnergyLQR``), so this module stays free of any
numeric design.  Where ``V = e^T P e`` decreases on the boundary of the set
under the LQR on the nonlinear plant, the set is positively invariant: once
entered, it is never left, and the hand-over happens once.
"""

import sympy as sp

from derive import model
from derive.controllers import ControlLaw
from derive.model import thetaddot, xddot
from derive.symbols import F, theta, thetadot, x, xdot

# Swing-up gains and the cart position command.
k_E, k_x, k_v, x_ref = sp.symbols("k_E k_x k_v x_ref", real=True)
# LQR gain row, u = -K e, and the upper triangle of the Riccati solution P (symmetric), and the catch level.
K = sp.symbols("K_x K_theta K_xdot K_thetadot", real=True)
P_NAMES = ("P11", "P12", "P13", "P14", "P22", "P23", "P24", "P33", "P34", "P44")
P_ENTRIES = sp.symbols(" ".join(P_NAMES), real=True)
rho = sp.Symbol("rho", real=True)
GAINS = (k_E, k_x, k_v, x_ref, *K, *P_ENTRIES, rho)

#: The commanded cart acceleration, a free symbol until it is given by the swing-up rule.
v = sp.Symbol("v", real=True)


def pendulum_energy() -> sp.Expr:
    """E_p: the plant's energy E with the cart at rest, ``(J + m l^2) thetadot^2 / 2 + m g l (cos(theta) - 1)``."""
    return sp.expand(model.energy().subs(xdot, 0))


def upright_energy() -> sp.Expr:
    """E_up: E_p upright at rest (theta = 0, thetadot = 0); 0 for this potential."""
    return pendulum_energy().subs({theta: 0, thetadot: 0})


def commanded_acceleration() -> sp.Expr:
    """xddot_d = k_E thetadot cos(theta) (E_p - E_up) - k_x (x - x_ref) - k_v xdot (Astrom-Furuta, Tedrake ch. 3)."""
    return k_E * thetadot * sp.cos(theta) * (pendulum_energy() - upright_energy()) - k_x * (x - x_ref) - k_v * xdot


def pfl_force(acceleration: sp.Expr = v) -> sp.Expr:
    """The collocated PFL force: F solved (with thetaddot) from the Euler-Lagrange equations, xddot = ``acceleration``.

    With ``acceleration = v`` the result is ``F = (det D / (J + m l^2)) v + beta xdot
    - m l sin(theta) thetadot^2 + m^2 l^2 g sin(theta) cos(theta) / (J + m l^2)``.
    """
    residuals = model.euler_lagrange().subs(xddot, v)
    (solution,) = sp.solve(list(residuals), [F, thetaddot], dict=True)
    numerator, denominator = sp.fraction(sp.together(solution[F]))
    return (sp.collect(sp.expand(numerator), v) / denominator).subs(v, acceleration)


def wrap(angle: sp.Expr) -> sp.Expr:
    """The angle wrapped into (-pi, pi], written symbolically: atan2(sin, cos)."""
    return sp.atan2(sp.sin(angle), sp.cos(angle))


def error() -> sp.Matrix:
    """e = [x - x_ref, wrap(theta), xdot, thetadot]: the deviation from upright at rest at x_ref."""
    return sp.Matrix([x - x_ref, wrap(theta), xdot, thetadot])


def riccati_matrix() -> sp.Matrix:
    """P as a symmetric matrix of the gains P11..P44."""
    entries = dict(zip(P_NAMES, P_ENTRIES, strict=True))
    return sp.Matrix(4, 4, lambda i, j: entries[f"P{min(i, j) + 1}{max(i, j) + 1}"])


def lqr_force() -> sp.Expr:
    """u = -K e."""
    return -(sp.Matrix([K]) * error())[0]


def lyapunov() -> sp.Expr:
    """V = e^T P e, the LQR's cost-to-go (not expanded: x - x_ref stays one term, so no cancellation)."""
    e, P = error(), riccati_matrix()
    return sum((P[i, j] * e[i] * e[j] * (1 if i == j else 2) for i in range(4) for j in range(i, 4)), sp.Integer(0))


def law_energy_lqr() -> sp.Expr:
    """The hybrid law: the LQR inside ``V < rho``, the energy swing-up through PFL outside."""
    return sp.Piecewise((lqr_force(), lyapunov() < rho), (pfl_force(commanded_acceleration()), True))


ENERGY_LQR = ControlLaw(
    name="energy_lqr",
    summary="Energy swing-up (Astrom-Furuta, through collocated PFL) with an LQR catch inside e^T P e < rho",
    gains=GAINS,
    gain_doc={
        "k_E": "energy gain: cart acceleration per (rad/s) of thetadot cos(theta) per J of E_p - E_up, m/(s rad J)",
        "k_x": "cart position gain of the swing-up, (m/s^2)/m = 1/s^2",
        "k_v": "cart velocity gain of the swing-up, (m/s^2)/(m/s) = 1/s",
        "x_ref": "commanded cart position, m",
        "K_x": "LQR gain on x - x_ref, N/m (u = -K e)",
        "K_theta": "LQR gain on wrap(theta), N/rad",
        "K_xdot": "LQR gain on xdot, N s/m",
        "K_thetadot": "LQR gain on thetadot, N s/rad",
        **{
            name: f"Riccati solution entry {name} (= P{name[2]}{name[1]}), LQR cost per unit e{name[1]} e{name[2]}"
            for name in P_NAMES
        },
        "rho": "catch level: the LQR acts where e^T P e < rho, units of the LQR cost",
    },
    law=law_energy_lqr(),
)
