"""Energy swing-up + LQR for any plant with one pendulum angle (issue 19, item 4): the law composed from a plant's
model (pendulum/model/_energy_plant.py) against the cart-pole's law derived symbolically in derive/ (a second
method), the energy-decay identity it is built on against the independent Furuta model of tests/reference_plants.py
(a closed form), and the Furuta swing-up from hanging under a torque limit."""

import math

import numpy as np
import pytest

import pendulum
from pendulum.errors import InputError
from pendulum.model import casadi_function
from pendulum.model._energy_plant import energy_law
from tests import reference_plants as ref

RNG_SEED = 20


def test_the_law_composed_from_the_cartpoles_model_is_the_emitted_one():
    rng = np.random.default_rng(RNG_SEED)
    composed, emitted = energy_law(pendulum.plant("cartpole")), casadi_function("u_energy_lqr")
    base = pendulum.EnergyLQR().vector()
    for _ in range(200):
        state = rng.uniform([-2, -4, -3, -8], [2, 4, 3, 8])
        gains = base * rng.uniform(0.5, 2.0, base.size)
        if rng.uniform() < 0.5:
            gains[-1] = 1e-300  # the swing-up branch
        params = pendulum.Params(M=rng.uniform(0.5, 2), m=rng.uniform(0.1, 1), l=rng.uniform(0.1, 1), beta=0.2)
        a = float(composed(state, gains, params.vector()))
        b = float(emitted(state, gains, params.vector()))
        assert a == pytest.approx(b, rel=1e-10, abs=1e-10)


def test_the_furuta_pump_decays_the_energy_error_as_the_closed_form_says():
    """At phidot = 0, without pendulum damping and with k_x = k_v = 0, the swing-up branch gives
    dE_p/dt = -k_E L_r m_p l_p cos(theta)^2 thetadot^2 (E_p - E_up), on the independent model."""
    furuta = pendulum.plant("furuta")
    params = furuta.Params(b_p=0.0)
    values = {p.name: getattr(params, p.name) for p in furuta.parameters}
    controller = pendulum.EnergyLQR(params=params, k_E=3e4, k_x=0.0, k_v=0.0, R=50.0)
    gains = controller.vector()
    gains[-1] = 1e-300  # the swing-up branch everywhere
    law = controller.law()
    rng = np.random.default_rng(RNG_SEED)

    def pendulum_energy(theta, thetadot):
        return ref.furuta_energy([0.0, theta, 0.0, thetadot], values)

    upright = pendulum_energy(0.0, 0.0)
    h = 1e-6
    for _ in range(50):
        phi, theta, thetadot = rng.uniform(-3, 3), rng.uniform(0.3, 2 * math.pi - 0.3), rng.uniform(-15, 15)
        state = [phi, theta, 0.0, thetadot]
        u = float(law(state, gains, params.vector()))
        thetaddot = ref.furuta_rhs(state, u, values)[3]
        d_theta = (pendulum_energy(theta + h, thetadot) - pendulum_energy(theta - h, thetadot)) / (2 * h)
        d_rate = (pendulum_energy(theta, thetadot + h) - pendulum_energy(theta, thetadot - h)) / (2 * h)
        rate = d_theta * thetadot + d_rate * thetaddot
        coupling = params.L_r * params.m_p * params.l_p
        expected = -3e4 * coupling * math.cos(theta) ** 2 * thetadot**2 * (pendulum_energy(theta, thetadot) - upright)
        assert rate == pytest.approx(expected, rel=1e-5, abs=1e-9)


def test_the_furuta_pendulum_swings_up_from_hanging_under_a_torque_limit():
    furuta = pendulum.plant("furuta")
    controller = pendulum.EnergyLQR(params=furuta.Params(), k_E=3e4, k_x=1.0, k_v=2.0, R=50.0)
    assert controller.plant is furuta and controller.gain_names[4:8] == ("K_phi", "K_theta", "K_phidot", "K_thetadot")
    start, params = [0, math.pi - 0.01, 0, 0], furuta.Params()
    runs = {
        method: pendulum.simulate(start, 15.0, params=params, controller=controller, u_max=0.1, method=method)
        for method in ("auto", "cvodes")
    }
    for method, run in runs.items():
        assert run.status == "converged", (method, run.message)
        assert np.abs(run.u).max() <= 0.1 + 1e-12
    metrics = runs["auto"].metrics()
    assert 0 < metrics.swing_up_time < 1.0
    assert abs(runs["auto"].metrics().swing_up_time - runs["cvodes"].metrics().swing_up_time) < 0.01
    again = controller.with_gains(controller.vector())
    assert again.plant is furuta and again.gain_names == controller.gain_names and again.rho == controller.rho


def test_a_plant_with_two_pendulum_angles_is_refused_by_name():
    with pytest.raises(InputError, match="'double_cartpole' plant has 2"):
        pendulum.EnergyLQR(params=pendulum.plant("double_cartpole").Params())
