"""Energy conservation and the power balance dE/dt = u xdot - beta xdot^2, by high-accuracy integration."""

import numpy as np
from scipy.integrate import solve_ivp

import pendulum
from pendulum.model import casadi_function, closed_loop_of, evaluate
from tests import reference_model as ref

T_FINAL = 20.0


def integrate(rhs, y0):
    t_eval = np.linspace(0.0, T_FINAL, 401)
    sol = solve_ivp(rhs, (0.0, T_FINAL), y0, method="DOP853", rtol=1e-13, atol=1e-13, t_eval=t_eval)
    assert sol.success, sol.message
    return sol.t, sol.y.T


def test_energy_is_conserved_without_input_or_friction():
    params = pendulum.Params(beta=0.0)
    f = casadi_function("f")
    p = params.vector()

    def rhs(_t, y):
        return np.asarray(f(y, 0.0, p)).ravel()

    # A large swing: released 0.6 rad from upright with the cart moving, it swings through the bottom.
    _, states = integrate(rhs, [0.0, 0.6, 0.4, 0.0])
    E = pendulum.energy(states, params=params)
    scale = abs(E[0]) + params.m * params.g * params.l
    assert np.max(np.abs(E - E[0])) <= 1e-9 * scale
    assert np.ptp(states[:, 1]) > 4.0  # the pendulum really swung


def test_energy_change_equals_work_of_control_minus_friction_losses():
    params = pendulum.Params(beta=0.5)
    controller = pendulum.Unified()
    f_cl = closed_loop_of(controller).rhs
    k, p = controller.vector(), params.vector()

    def rhs(_t, y):
        u = ref.unified_force(y[:4], k)  # law (9), tests/reference_model.py
        xd = y[2]
        power = u * xd - params.beta * xd**2
        return np.append(np.asarray(f_cl(y[:4], k, p)).ravel(), power)

    _, y = integrate(rhs, [0.01, np.pi, 0.0, 0.0, 0.0])
    states, work = y[:, :4], y[:, 4]
    (E,) = evaluate("energy", states, p)
    E = E[:, 0]
    scale = np.max(np.abs(E)) + params.m * params.g * params.l
    assert np.max(np.abs((E - E[0]) - work)) <= 1e-9 * scale
    assert np.ptp(E) > params.m * params.g * params.l  # the controller moved a lot of energy
