"""Energy swing-up with an LQR catch for any plant with one pendulum angle, composed in CasADi from its model.

The cart-pole's law is derived symbolically in derive/controllers/energy_lqr.py and emitted as
``u_energy_lqr``; this module builds the same law for another plant (the Furuta pendulum) from the
plant's generated ``D(q) qddot = forcing(q, qdot, u)`` and energy, with no symbolic step.  Built for the
cart-pole, it is the emitted law to rounding (tests/test_energy_plant.py): the two are a check of each other.

Swing-up (Astrom & Furuta, "Swinging up a pendulum by energy control", Automatica 36(2), 2000), through
collocated partial feedback linearisation on the track coordinate ``s`` (the cart, the Furuta arm): the
input makes ``sddot`` the commanded

    v = k_E (D_sa(q) / |D_sa(up)|) thetadot (E_p - E_up) - k_x (s - x_ref) - k_v sdot

where ``a`` is the pendulum angle, ``D_sa`` the mass matrix's coupling of the two, ``E_p`` the plant's
energy with ``sdot = 0`` (the pendulum's own) and ``E_up`` its value upright at rest.  The pendulum's
equation gives ``dE_p/dt = -D_sa thetadot sddot + (terms in sdot)``, so with ``k_x = k_v = 0`` and ``sdot``
small, ``d(E_p - E_up)/dt = -k_E D_sa^2 / |D_sa(up)| thetadot^2 (E_p - E_up)``: the energy error decays.
For the cart-pole ``D_sa = m l cos(theta)``, and the rule is the emitted one,
``k_E thetadot cos(theta) (E_p - E_up)``; for the Furuta pendulum ``D_sa = -L_r m_p l_p cos(theta)``, so
the sign of the pump is the opposite one, which the ratio carries.  (On the Furuta pendulum the arm's
speed enters the pendulum's equation through ``phidot^2 sin(theta) cos(theta)``: the decay is then
approximate, as in Astrom & Furuta's own treatment.)

Catch: ``u = -K e`` inside the level set ``e^T P e < rho``, ``e`` the state minus the upright equilibrium
(the track coordinate shifted by ``x_ref``, the pendulum angle wrapped by ``atan2(sin, cos)``).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

from pendulum.errors import InputError
from pendulum.model._plant import Plant

__all__ = ["energy_gain_names", "energy_law", "upper_triangle"]


def upper_triangle(n: int) -> tuple[tuple[int, int], ...]:
    """The (i, j) of the upper triangle of an n x n matrix, row by row: P11, P12, ..., Pnn."""
    return tuple((i, j) for i in range(n) for j in range(i, n))


def energy_gain_names(plant: Plant) -> tuple[str, ...]:
    """The gain vector of the plant's energy law: ``k_E, k_x, k_v, x_ref``, ``K_<state>``, ``P<i><j>``, ``rho``."""
    n = plant.n_states
    K = (f"K_{name}" for name in plant.state_names)
    P = (f"P{i + 1}{j + 1}" for i, j in upper_triangle(n))
    return ("k_E", "k_x", "k_v", "x_ref", *K, *P, "rho")


def check_single_pendulum(plant: Plant) -> int:
    """The index of the plant's one pendulum angle; an InputError for a plant with none or several."""
    if len(plant.roles.angles) != 1:
        raise InputError(
            f"EnergyLQR swings up a plant with one pendulum angle; the {plant.name!r} plant has "
            f"{len(plant.roles.angles)} (for the double pendulum use pendulum.LQR at upright, or an optimal "
            "swing-up, pendulum.optimal.swing_up)"
        )
    return plant.roles.angles[0]


@lru_cache(maxsize=16)  # one law per plant: every EnergyLQR of a plant shares its compiled code
def energy_law(plant: Plant) -> ca.Function:
    """The law ``(state, gains, params) -> u`` of the module's docstring for ``plant`` (gains as
    :func:`energy_gain_names`).

    Examples
    --------
    >>> import pendulum
    >>> law = energy_law(pendulum.plant("furuta"))
    >>> law.name(), law.nnz_in(1)
    ('energy_lqr_furuta', 19)
    """
    angle = check_single_pendulum(plant)
    n, half, track = plant.n_states, plant.n_states // 2, plant.roles.track
    state = ca.SX.sym("state", n)
    gains = ca.SX.sym("gains", len(energy_gain_names(plant)))
    params = ca.SX.sym("params", len(plant.parameters))
    k_E, k_x, k_v, x_ref = gains[0], gains[1], gains[2], gains[3]
    K = gains[4 : 4 + n]
    pairs = upper_triangle(n)
    P = ca.SX.zeros(n, n)
    for k, (i, j) in enumerate(pairs):
        P[i, j] = P[j, i] = gains[4 + n + k]
    rho = gains[-1]

    upright = ca.DM(plant.equilibria[plant.upright])
    D = plant.mass_matrix_function(state, params)
    free = plant.forcing_function(state, 0.0, params)
    per_unit = plant.forcing_function(state, 1.0, params) - free  # the forcing is affine in u
    at_rest = ca.vertcat(*[0.0 if i == track + half else state[i] for i in range(n)])
    pendulum_energy = plant.energy_function(at_rest, params)
    upright_energy = plant.energy_function(upright, params)
    coupling = D[track, angle] / ca.fabs(plant.mass_matrix_function(upright, params)[track, angle])
    v = k_E * coupling * state[angle + half] * (pendulum_energy - upright_energy)
    v = v - k_x * (state[track] - x_ref) - k_v * state[track + half]
    # collocated PFL: the input that makes the track coordinate's acceleration v
    drift, gain = ca.solve(D, free)[track], ca.solve(D, per_unit)[track]
    u_swing = (v - drift) / gain

    target = upright + ca.DM([1.0 if i == track else 0.0 for i in range(n)]) * x_ref
    error = state - target
    error[angle] = ca.atan2(ca.sin(error[angle]), ca.cos(error[angle]))
    cost = ca.dot(error, ca.mtimes(P, error))
    u = ca.if_else(cost < rho, -ca.dot(K, error), u_swing)
    return ca.Function(f"energy_lqr_{plant.name}", [state, gains, params], [u], ["state", "gains", "params"], ["u"])
