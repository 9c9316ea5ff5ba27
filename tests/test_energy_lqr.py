"""The energy swing-up with an LQR catch (``pendulum.EnergyLQR``) against what the test computes itself.

Everything the law is checked against is written here from the printed eqs. (1)-(2)
(tests/reference_model.py): the upright linearisation by complex step, the Riccati solution by
``scipy.linalg.solve_continuous_are``, the PFL force as the force for which the model's cart
acceleration is the commanded one, and the hybrid closed loop by SciPy's DOP853 with the
hand-over located as an event.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

import pendulum
from pendulum.model import casadi_function, evaluate, numpy_expressions
from tests import reference_model as ref

PLANT = pendulum.Params()
# The documented defaults, written again: Q = diag(1, 10, 1, 1), R = 0.1, k_E = 1, k_x = 1, k_v = 2, theta_catch = 0.3.
Q_DEFAULT = np.diag([1.0, 10.0, 1.0, 1.0])
R_DEFAULT = 0.1
THETA_CATCH = 0.3
HANGING = np.array([0.01, math.pi, 0.0, 0.0])  # the paper's start (Section IV)


def upright_linearisation(plant: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A = df/dstate, B = df/du (4, 1) of the reference model at upright rest, by complex step (exact to rounding)."""
    A, B = ref.open_loop_jacobians(np.zeros(4), plant)
    return A, B[:, None]


def scipy_lqr(plant: np.ndarray, Q: np.ndarray, R: float) -> tuple[np.ndarray, np.ndarray]:
    """K = R^-1 B^T P with P from SciPy's continuous algebraic Riccati solver."""
    A, B = upright_linearisation(plant)
    P = solve_continuous_are(A, B, Q, np.array([[R]]))
    return (B.T @ P) / R, P


def wrap(theta):
    """Wrapped into (-pi, pi] by the complex exponential (not by the law's atan2)."""
    return np.angle(np.exp(1j * np.asarray(theta)))


def deviation(states, x_ref):
    states = np.atleast_2d(states)
    return np.column_stack([states[:, 0] - x_ref, wrap(states[:, 1]), states[:, 2], states[:, 3]])


def pendulum_energy(states, plant):
    """E_p = (J + m l^2) thetadot^2 / 2 + m g l (cos(theta) - 1): the pendulum alone, the cart at rest."""
    states = np.atleast_2d(states)
    _, m, l, g, _, J = np.moveaxis(np.atleast_2d(plant), -1, 0)
    return 0.5 * (J + m * l**2) * states[:, 3] ** 2 + m * g * l * (np.cos(states[:, 1]) - 1.0)


def commanded_acceleration(states, plant, k_E, k_x, k_v, x_ref):
    """xddot_d = k_E thetadot cos(theta) (E_p - E_up) - k_x (x - x_ref) - k_v xdot, E_up = 0 (upright at rest)."""
    states = np.atleast_2d(states)
    x, th, xd, thd = states.T
    return k_E * thd * np.cos(th) * pendulum_energy(states, plant) - k_x * (x - x_ref) - k_v * xd


class HybridReference:
    """The hybrid law written here: PFL energy swing-up, then u = -K e from the first time e^T P e = rho."""

    def __init__(
        self, plant, *, k_E=1.0, k_x=1.0, k_v=2.0, x_ref=0.0, Q=Q_DEFAULT, R=R_DEFAULT, theta_catch=0.3, true_plant=None
    ):
        # ``plant`` is what the law knows (PFL and LQR design); ``true_plant`` what is integrated (default: the same).
        self.plant, self.gains = plant, (k_E, k_x, k_v, x_ref)
        self.true_plant = plant if true_plant is None else true_plant
        self.law_plant, self.integrated = tuple(plant.tolist()), tuple(self.true_plant.tolist())  # plain floats
        self.x_ref = x_ref
        self.K, self.P = scipy_lqr(plant, Q, R)
        self.rho = self.P[1, 1] * theta_catch**2

    def V(self, states):
        e = deviation(states, self.x_ref)
        return np.einsum("bi,ij,bj->b", e, self.P, e)

    def energy_force(self, s):
        commanded = commanded_acceleration(s, self.plant, *self.gains)[0]
        return ref.scalar_force_for_cart_acceleration(s, commanded, self.law_plant)

    def lqr_force(self, s):
        return -(self.K @ deviation(s, self.x_ref)[0])[0]

    def solve(self, x0, t_final, t_eval):
        """DOP853 at 1e-12 with the energy law until the event V = rho, then the LQR from there on."""

        def rhs(force):
            return lambda _t, s: [s[2], s[3], *ref.scalar_accelerations(s, force(s), self.integrated)]

        def caught(_t, s):
            return self.V(s)[0] - self.rho

        caught.terminal, caught.direction = True, -1
        options = dict(method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
        first = solve_ivp(rhs(self.energy_force), (0.0, t_final), x0, events=caught, **options)
        assert first.success
        if first.status == 0:  # never caught
            return first.sol(t_eval).T, math.inf, first.sol, None
        t_catch = float(first.t_events[0][0])
        second = solve_ivp(rhs(self.lqr_force), (t_catch, t_final), first.y_events[0][0], **options)
        assert second.success
        states = np.where((t_eval < t_catch)[:, None], first.sol(np.minimum(t_eval, t_catch)).T, 0.0)
        states[t_eval >= t_catch] = second.sol(t_eval[t_eval >= t_catch]).T
        return states, t_catch, first.sol, second.sol


# --- the LQR and the linearisation ------------------------------------------------------------------


@pytest.mark.parametrize(
    "plant, Q, R",
    [
        (PLANT, Q_DEFAULT, R_DEFAULT),
        (pendulum.Params(M=2.0, m=0.4, l=0.5, beta=0.3, J=0.01), np.diag([5.0, 1.0, 0.5, 2.0]), 1.0),
    ],
    ids=["paper-defaults", "other-plant-and-weights"],
)
def test_K_and_P_equal_scipys_riccati_solution_on_the_hand_linearised_plant(plant, Q, R):
    ctrl = pendulum.EnergyLQR(params=plant, Q=Q, R=R)
    K, P = scipy_lqr(plant.vector(), Q, R)
    assert ctrl.K.shape == (1, 4) and ctrl.P.shape == (4, 4)
    np.testing.assert_allclose(ctrl.K, K, rtol=1e-8)
    np.testing.assert_allclose(ctrl.P, P, rtol=1e-8)
    A, B = upright_linearisation(plant.vector())
    closed = np.linalg.eigvals(A - B @ ctrl.K)
    assert np.all(closed.real < 0), closed


def test_the_defaults_are_the_documented_q_r_and_gains():
    ctrl = pendulum.EnergyLQR()
    np.testing.assert_array_equal(ctrl.Q, Q_DEFAULT)
    assert ctrl.R == R_DEFAULT and (ctrl.k_E, ctrl.k_x, ctrl.k_v, ctrl.x_ref) == (1.0, 1.0, 2.0, 0.0)
    assert ctrl.rho == pytest.approx(ctrl.P[1, 1] * THETA_CATCH**2, rel=1e-15)


@pytest.mark.parametrize("equilibrium, theta", [("up", 0.0), ("down", math.pi)])
def test_statespace_is_the_hand_linearised_plant_as_a_python_control_system(equilibrium, theta):
    import control

    plant = pendulum.Params(M=1.5, beta=0.2)
    sys = pendulum.statespace(params=plant, equilibrium=equilibrium)
    assert isinstance(sys, control.StateSpace)
    A, B = ref.open_loop_jacobians([0.0, theta, 0.0, 0.0], plant.vector())
    np.testing.assert_allclose(sys.A, A, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sys.B[:, 0], B, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(sys.C, np.eye(4))
    np.testing.assert_array_equal(sys.D, np.zeros((4, 1)))
    assert sys.state_labels == ["x", "theta", "xdot", "thetadot"] and sys.input_labels == ["F"]


# --- the law, pointwise -----------------------------------------------------------------------------


def _random_law_inputs(rng, n):
    plants = ref.random_params(rng, n)
    states = ref.random_states(rng, n)
    k_E, k_x, k_v, x_ref = rng.uniform(0, 5, n), rng.uniform(0, 5, n), rng.uniform(0, 5, n), rng.uniform(-3, 3, n)
    return plants, states, (k_E, k_x, k_v, x_ref)


def _gain_rows(swing, K, P_upper, rho):
    n = swing[0].size
    return np.column_stack([*swing, np.broadcast_to(K, (n, 4)), np.broadcast_to(P_upper, (n, 10)), rho])


P_IDENTITY = np.array([1.0, 0, 0, 0, 1.0, 0, 0, 1.0, 0, 1.0])  # P11, P12, ..., P44 of the identity


def test_pfl_force_makes_the_cart_acceleration_the_commanded_one_at_100_random_states(rng):
    plants, states, swing = _random_law_inputs(rng, 100)
    gains = _gain_rows(swing, np.zeros(4), P_IDENTITY, np.full(100, -1.0))  # e^T e < -1 never: always the swing-up
    (u,) = evaluate("u_energy_lqr", states, gains, plants)
    accelerations = ref.accelerations(states, u[:, 0], plants)  # the test's own 2x2 solve of eqs. (1)-(2)
    commanded = commanded_acceleration(states, plants, *swing)
    np.testing.assert_allclose(accelerations[:, 0], commanded, rtol=1e-9, atol=1e-9)
    rows = zip(states, commanded, plants, strict=True)
    pfl = [ref.scalar_force_for_cart_acceleration(s, a, tuple(p)) for s, a, p in rows]  # the force for `commanded`
    np.testing.assert_allclose(u[:, 0], pfl, rtol=1e-10, atol=1e-9)


def test_pendulum_energy_rate_under_the_swing_up_is_the_derived_identity(rng):
    # d/dt (E_p - E_up) = -m l k_E (thetadot cos)^2 (E_p - E_up) + m l thetadot cos (k_x (x - x_ref) + k_v xdot),
    # checked with the reference accelerations under the emitted force: with k_x = k_v = 0 it never raises |E_p|.
    plants, states, swing = _random_law_inputs(rng, 100)
    gains = _gain_rows(swing, np.zeros(4), P_IDENTITY, np.full(100, -1.0))
    (u,) = evaluate("u_energy_lqr", states, gains, plants)
    thetaddot = ref.accelerations(states, u[:, 0], plants)[:, 1]
    _, m, l, g, _, J = plants.T
    x, th, xd, thd = states.T
    rate = (J + m * l**2) * thd * thetaddot - m * g * l * np.sin(th) * thd
    k_E, k_x, k_v, x_ref = swing
    c = thd * np.cos(th)
    expected = -m * l * k_E * c**2 * pendulum_energy(states, plants) + m * l * c * (k_x * (x - x_ref) + k_v * xd)
    np.testing.assert_allclose(rate, expected, rtol=1e-8, atol=1e-8 * np.abs(rate).max())


def test_inside_the_catch_region_the_force_is_minus_K_times_the_wrapped_deviation(rng):
    plants, states, swing = _random_law_inputs(rng, 100)
    K = rng.uniform(-50, 50, 4)
    gains = _gain_rows(swing, K, P_IDENTITY, np.full(100, 1e9))  # everything inside
    (u,) = evaluate("u_energy_lqr", states, gains, plants)
    np.testing.assert_allclose(u[:, 0], -deviation(states, swing[3]) @ K, rtol=1e-12, atol=1e-9)


def test_numpy_expressions_of_the_law_equal_the_casadi_function_on_both_branches(rng):
    plants, states, swing = _random_law_inputs(rng, 200)
    ctrl = pendulum.EnergyLQR()
    rho = np.where(np.arange(200) % 2 == 0, 1e9, -1.0)  # alternate LQR / swing-up
    gains = _gain_rows(swing, ctrl.K[0], ctrl.vector()[8:18], rho)
    (u,) = evaluate("u_energy_lqr", states, gains, plants)
    (u_numpy,) = numpy_expressions("u_energy_lqr")(states.T, gains.T, plants.T)[0]
    np.testing.assert_allclose(u_numpy, u[:, 0], rtol=1e-12, atol=1e-12)
    assert casadi_function("u_energy_lqr").size_in(1) == (19, 1)


# --- the hybrid closed loop ---------------------------------------------------------------------------

# k_x = k_v = 0: the form for which the derived rate is -m l k_E (thetadot cos)^2 (E_p - E_up), never raising
# |E_p - E_up|.  Start: below horizontal, short of the upright energy, so the swing-up acts and then hands over.
PUMPED_X0 = np.array([0.0, 2.5, 0.0, -3.0])


@pytest.fixture(scope="module")
def pumped():
    """``(reference, t, states, t_catch, energy_phase)`` of the k_x = k_v = 0 swing-up from PUMPED_X0 over 4 s."""
    reference = HybridReference(PLANT.vector(), k_x=0.0, k_v=0.0)
    t = np.linspace(0.0, 4.0, 4001)
    states, t_catch, energy_phase, _ = reference.solve(PUMPED_X0, 4.0, t)
    return reference, t, states, t_catch, energy_phase


def test_energy_approaches_E_up_monotonically_while_the_swing_up_acts_and_the_hand_over_matches_scipy(pumped):
    reference, t, states, t_catch, energy_phase = pumped
    assert 0.5 < t_catch < 2.0, t_catch  # the swing-up acts for a while, then the LQR catches
    fine = np.linspace(0.0, t_catch, 20_001)
    distance = np.abs(pendulum_energy(energy_phase(fine).T, PLANT.vector()))
    assert distance[-1] < 0.2 * distance[0]
    assert np.all(np.diff(distance) <= 1e-12), np.diff(distance).max()  # never rises (to rounding)
    assert np.all(reference.V(states[t > t_catch]) < reference.rho)  # caught once, stays caught

    ctrl = pendulum.EnergyLQR(k_x=0.0, k_v=0.0)
    traj = pendulum.simulate(PUMPED_X0, 4.0, controller=ctrl, rtol=1e-11, atol=1e-11, n_points=4001)
    inside = reference.V(traj.states) < reference.rho
    first = int(np.argmax(inside))
    assert inside[first:].all() and t[first - 1] <= t_catch <= t[first]  # the same hand-over, once
    project_distance = np.abs(pendulum_energy(traj.states[:first], PLANT.vector()))
    assert np.all(np.diff(project_distance) <= 1e-9)
    # CVODES at 1e-11 against DOP853 at 1e-12: the 1e-6 the README's Accuracy section documents at 1e-10.
    np.testing.assert_allclose(traj.states, states, rtol=0, atol=1e-6)


def test_with_the_total_energy_the_approach_would_not_be_monotone(pumped):
    # Why the law uses the pendulum's own energy: along the same swing-up, the plant's total energy E
    # (cart kinetic energy included) moves away from E_up = 0 at times.
    _, _, _, t_catch, energy_phase = pumped
    fine = energy_phase(np.linspace(0.0, t_catch, 20_001)).T
    total = np.abs(ref.energy(fine, PLANT.vector()))
    assert np.diff(total).max() > 1e-6  # a rise six orders above the rounding that bounds E_p's (1e-12)


@pytest.mark.parametrize("x_ref", [0.0, 3.0], ids=["case1", "case2"])
def test_from_hanging_on_the_papers_plant_it_swings_up_settles_and_hands_over_once(x_ref):
    reference = HybridReference(PLANT.vector(), x_ref=x_ref)
    t = np.linspace(0.0, 20.0, 2001)
    states, t_catch, _, _ = reference.solve(HANGING, 20.0, t)
    traj = pendulum.simulate(
        HANGING, 20.0, controller=pendulum.EnergyLQR(x_ref=x_ref), rtol=1e-11, atol=1e-11, n_points=2001
    )
    inside = reference.V(traj.states) < reference.rho
    assert np.count_nonzero(np.diff(inside.astype(int))) == 1 and inside[-1]  # one hand-over, never undone
    first = int(np.argmax(inside))
    assert t[first - 1] <= t_catch <= t[first]
    final = deviation(traj.states[-1], x_ref)[0]
    np.testing.assert_allclose(final, 0.0, atol=1e-6)  # upright at rest at x_ref
    np.testing.assert_allclose(traj.states, states, rtol=0, atol=5e-5)  # README, Accuracy: 1e-6 / 5e-5 at 1e-10


def test_a_swing_up_modelled_at_1_kg_never_brings_a_1_2_kg_pendulum_to_the_catch_while_law_9_swings_it_up():
    # The PFL force and E_p use the model; law (9) uses none.  With m = 1.2 kg in the plant and the paper's
    # m = 1 kg in the energy-LQR's swing-up *and* LQR (a law written here: the product's EnergyLQR takes the
    # simulated plant in its swing-up, tests/test_findings.py), the swing-up never reaches the catch region in
    # 30 s (the pendulum keeps turning over the top); law (9) swings up and holds it.
    true = pendulum.Params(m=1.2).vector()
    t = np.linspace(0.0, 30.0, 301)
    states, t_catch, _, _ = HybridReference(PLANT.vector(), true_plant=true).solve(HANGING, 30.0, t)
    assert t_catch == math.inf and np.abs(np.diff(states[-100:, 1])).sum() > 2 * math.pi  # turns in the last 10 s
    gains = np.array([2.0, 140.0, 6.0, 60.0, 3.0, 0.0])
    law9 = solve_ivp(ref.scalar_closed_loop(true, gains), (0.0, 30.0), HANGING, method="DOP853", rtol=1e-12,
                     atol=1e-12, t_eval=t)  # fmt: skip
    assert np.abs(wrap(law9.y[1, t >= 2.0])).max() < math.pi / 2 and abs(wrap(law9.y[1, -1])) < 1e-2


def test_the_catch_region_is_positively_invariant_under_the_lqr_on_the_nonlinear_plant(rng):
    # V = e^T P e decreases on 100,000 points of the boundary e^T P e = rho of the default region (theta_catch = 0.3),
    # so a run that enters it never leaves: the hand-over happens once.
    K, P = scipy_lqr(PLANT.vector(), Q_DEFAULT, R_DEFAULT)
    rho = P[1, 1] * THETA_CATCH**2
    z = rng.normal(size=(100_000, 4))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    e = np.sqrt(rho) * np.linalg.solve(np.linalg.cholesky(P).T, z.T).T
    np.testing.assert_allclose(np.einsum("bi,ij,bj->b", e, P, e), rho, rtol=1e-10)
    for x_ref in (0.0, 3.0):
        states = e + np.array([x_ref, 0.0, 0.0, 0.0])
        f = ref.open_loop(states, -(e @ K[0]), np.broadcast_to(PLANT.vector(), (len(e), 6)))
        V_dot = 2.0 * np.einsum("bi,ij,bj->b", e, P, f)
        assert V_dot.max() < 0.0, V_dot.max()


def test_the_compiled_batch_runs_the_same_law_with_per_run_commands():
    ctrl = pendulum.EnergyLQR()
    rows = np.tile(ctrl.vector(), (2, 1))
    rows[1, 3] = 3.0  # x_ref of case 2
    batch = pendulum.simulate_batch(np.tile(HANGING, (2, 1)), 15.0, controller=ctrl, gains=rows)
    assert batch.status.tolist() == ["converged", "converged"]
    np.testing.assert_allclose(deviation(batch.final, np.array([0.0, 3.0])), 0.0, atol=1e-6)


# --- the controller protocol and bad input -----------------------------------------------------------


def test_energy_lqr_implements_the_controller_protocol_and_with_gains_round_trips():
    ctrl = pendulum.EnergyLQR(x_ref=3.0)
    assert isinstance(ctrl, pendulum.Controller) and ctrl.emitted is None
    assert ctrl.gain_names == pendulum.model.EMITTED_CONTROLLERS["energy_lqr"]["gains"]
    again = ctrl.with_gains(ctrl.vector())
    np.testing.assert_array_equal(again.vector(), ctrl.vector())
    assert again.x_ref == 3.0 and again.Q is not None and again.theta_catch == pytest.approx(0.3)
    other = ctrl.with_gains(np.r_[ctrl.vector()[:4], ctrl.vector()[4:8] * 2, ctrl.vector()[8:]])
    assert other.Q is None and other.R is None
    with pytest.raises(ValueError, match="shape \\(19,\\)"):
        ctrl.with_gains([1.0, 2.0])


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(params=pendulum.Unified()), TypeError, "params must be"),
        (dict(Q=np.eye(3)), ValueError, "Q must be a \\(4, 4\\) matrix"),
        (dict(Q=np.array([[1.0, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])), ValueError, "symmetric"),
        (dict(Q=-np.eye(4)), ValueError, "positive semidefinite"),
        (dict(R=0.0), ValueError, "R must be positive"),
        (dict(R=float("nan")), ValueError, "R must be finite"),
        (dict(k_E=0.0), ValueError, "k_E must be positive"),
        (dict(k_x=-1.0), ValueError, "k_x must be non-negative"),
        (dict(theta_catch=2.0), ValueError, "theta_catch must be below pi/2"),
        (dict(x_ref="3"), ValueError, "x_ref must be a real number"),
    ],
)
def test_bad_arguments_are_rejected_naming_the_problem(kwargs, error, message):
    with pytest.raises(error, match=message):
        pendulum.EnergyLQR(**kwargs)


def test_arguments_are_keyword_only():
    with pytest.raises(TypeError):
        pendulum.EnergyLQR(pendulum.Params())  # type: ignore[misc]
    with pytest.raises(TypeError):
        pendulum.statespace(pendulum.Params())  # type: ignore[misc]
    with pytest.raises(ValueError, match="equilibrium must be one of up, down"):
        pendulum.statespace(equilibrium="sideways")
