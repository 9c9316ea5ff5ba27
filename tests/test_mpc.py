"""Nonlinear MPC (issue 20, items 3 and 8): the closed loop on the paper's cart-pole at 50 Hz, with and without a
20 % model error; one solve against a discrete-time LQR and its plan against SciPy integrations of the
hand-written model; fatrop against IPOPT; and every bad argument an InputError naming it."""

from functools import cache

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError, InputTypeError
from pendulum.optimal import MPC
from tests import reference_model

U_MAX, X_MAX, SAMPLE_TIME = 20.0, 0.5, 0.02
HANGING = np.array([0.0, np.pi, 0.0, 0.0])
NOMINAL = pendulum.Params()


@cache
def swing(error: tuple = ()):
    """A 50 Hz swing-up from hanging under the default MPC (predicting with the nominal model) of the plant
    ``Params(**dict(error))``: the run and the controller."""
    mpc = MPC(u_max=U_MAX, x_max=X_MAX)
    run = pendulum.simulate(
        HANGING, 5.0, params=pendulum.Params(**dict(error)), controller=mpc, sample_time=SAMPLE_TIME,
        u_max=U_MAX, x_max=X_MAX,
    )  # fmt: skip
    return run, mpc


@cache
def first_plan(solver: str, compiled: bool):
    """The first plan from hanging (the swing-up guess, then one solve) of an MPC with ``solver``."""
    mpc = MPC(u_max=U_MAX, x_max=X_MAX, solver=solver, compiled=compiled, tol=1e-9)
    mpc.sample(0.0, HANGING)
    return mpc


def assert_swings_up_within_limits(run, mpc):
    assert run.status == "converged", run.message
    assert np.abs(run.u).max() <= U_MAX + 1e-12
    assert np.abs(run.states[:, 0]).max() <= X_MAX  # (else the run would have stopped "off-track")
    assert mpc.failures == 0
    assert all(entry["success"] for entry in mpc.log)


# -- the closed loop ----------------------------------------------------------------------------------------


def test_swings_up_and_settles_the_paper_plant_from_hanging_at_50_hz_within_the_limits():
    run, mpc = swing()
    assert_swings_up_within_limits(run, mpc)
    assert len(mpc.log) == run.info["samples"] == int(np.floor(5.0 / SAMPLE_TIME * (1 + 1e-12))) + 1
    assert [entry["guess"] for entry in mpc.log[:2]] == ["swing-up", "shift"]
    assert {entry["guess"] for entry in mpc.log[1:]} == {"shift"}
    # upright (a whole number of turns) and at rest at the end
    final = np.array(run.states[-1])
    assert abs(pendulum.wrap_angle(final[1])) < 0.01 and np.abs(final[[0, 2, 3]]).max() < 0.02


@pytest.mark.parametrize("error", [(("m", 1.2),), (("l", 0.36),)], ids=["m+20%", "l+20%"])
def test_swings_up_a_plant_20_percent_off_the_model_it_predicts_with(error):
    run, mpc = swing(error)
    assert mpc.params == NOMINAL and run.params == pendulum.Params(**dict(error))
    assert_swings_up_within_limits(run, mpc)


def test_a_new_run_with_the_same_controller_starts_from_a_new_swing_up_guess():
    mpc = MPC(u_max=U_MAX, x_max=X_MAX)
    mpc.sample(0.0, HANGING)
    mpc.sample(0.02, HANGING)
    mpc.sample(0.0, HANGING)  # the time went back: a new run
    assert [entry["guess"] for entry in mpc.log] == ["swing-up", "shift", "swing-up"]


def test_without_a_compiler_the_virtual_machine_solves_the_same_problem(monkeypatch):
    reference = first_plan("fatrop", True)  # (before the patch: the shared plan is the compiled one)
    # the globals of the module MPC was defined in (a doctest run may have imported a second copy of it)
    monkeypatch.setitem(MPC.__init__.__globals__, "find_compiler", lambda: None)
    mpc = MPC(u_max=U_MAX, x_max=X_MAX, tol=1e-9)
    assert not mpc.compiled
    mpc.sample(0.0, HANGING)
    assert np.abs(mpc.plan.inputs - reference.plan.inputs).max() < 1e-6 * U_MAX


def test_attributes_of_a_sampled_controller():
    mpc = first_plan("fatrop", True)
    assert isinstance(mpc, pendulum.model.SampledController)
    assert mpc.name == "mpc" and mpc.x_ref == 0.0 and mpc.plant is pendulum.plant("cartpole")
    assert mpc.solver == "fatrop" and mpc.compiled == (pendulum.simulation.find_compiler() is not None)
    assert pendulum.MPC is MPC and pendulum.optimal.MPC is MPC


# -- the solve against independent references ---------------------------------------------------------------


def linearization_up(params) -> tuple[np.ndarray, np.ndarray]:
    A, B = reference_model.open_loop_jacobians(np.zeros(4), params.vector())
    return A, B.reshape(4, 1)


def test_first_input_near_upright_is_the_finite_horizon_discrete_lqr_with_the_lqr_cost_to_go():
    # Near upright with the limits inactive the NLP is the LQ problem of the linearisation discretised with a
    # held input: stage cost h (x'Qx + R u^2), terminal x'Px with P the continuous ARE's solution for Q, R.
    # Its first input is -K_0 x_0 from the Riccati recursion over the N intervals (SciPy's expm and ARE).
    Q, R, horizon, N = np.diag([50.0, 10.0, 5.0, 1.0]), 0.01, 1.0, 25
    h = horizon / N
    A, B = linearization_up(NOMINAL)
    block = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 5))]]) * h)
    Ad, Bd = block[:4, :4], block[:4, 4:]
    P = scipy.linalg.solve_continuous_are(A, B, Q, np.array([[R]]))
    for _ in range(N):
        K = np.linalg.solve(h * R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
        P = h * Q + Ad.T @ P @ (Ad - Bd @ K)
    x0 = np.array([0.002, -0.003, 0.001, 0.004])
    mpc = MPC(u_max=U_MAX, horizon=horizon, intervals=N, tol=1e-10)
    u = mpc.sample(0.0, x0)
    expected = float(-(K @ x0)[0])
    assert abs(expected) > 0.05  # far from the limit and from zero
    # the nonlinearity at |x| ~ 3e-3 is ~1e-5 relative (measured 1e-5); RK4 against expm ~1e-8
    assert u == pytest.approx(expected, rel=1e-4)


def reference_rk4(x, u, h, substeps=2):
    """RK4 on the hand-written model (not the generated one)."""

    def f(state):
        return reference_model.open_loop(state[None], np.array([u]), NOMINAL.vector()[None])[0]

    step = h / substeps
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + step / 2 * k1)
        k3 = f(x + step / 2 * k2)
        k4 = f(x + step * k3)
        x = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_plan_from_hanging_is_the_hand_written_model_under_its_held_inputs():
    mpc = first_plan("fatrop", True)
    plan = mpc.plan
    assert mpc.log[-1]["success"] and plan.states.shape == (26, 4) and plan.inputs.shape == (25,)
    assert np.allclose(plan.states[0], HANGING, rtol=0, atol=0)
    # the solvers relax bounds by ~1e-8 relative (sample() clips the input it applies)
    assert np.abs(plan.inputs).max() <= U_MAX * (1 + 1e-7)
    assert np.abs(plan.states[1:, 0]).max() <= X_MAX * (1 + 1e-7)
    rk4_defect, exact_defect, rk4_error = 0.0, 0.0, 0.0
    for k in range(plan.inputs.size):
        h, u = plan.times[k + 1] - plan.times[k], float(plan.inputs[k])
        rk4 = reference_rk4(plan.states[k], u, h)
        exact = solve_ivp(
            lambda t, x, u=u: reference_model.open_loop(x[None], np.array([u]), NOMINAL.vector()[None])[0],
            (0.0, h), plan.states[k], method="DOP853", rtol=1e-12, atol=1e-12,
        ).y[:, -1]  # fmt: skip
        rk4_defect = max(rk4_defect, np.abs(plan.states[k + 1] - rk4).max())
        exact_defect = max(exact_defect, np.abs(plan.states[k + 1] - exact).max())
        rk4_error = max(rk4_error, np.abs(rk4 - exact).max())
    assert rk4_defect < 1e-9  # the multiple-shooting defects closed to the solver's tolerance (measured 6e-13)
    assert exact_defect <= rk4_error + 1e-7  # the plan is as exact as RK4 with 2 steps of 20 ms
    assert rk4_error < 1e-4  # (measured 4e-5, in the fast part of the swing)


def test_fatrop_and_ipopt_and_the_virtual_machine_find_the_same_first_plan():
    fatrop, ipopt = first_plan("fatrop", True), first_plan("ipopt", False)
    assert fatrop.log[-1]["success"] and ipopt.log[-1]["success"] and not ipopt.compiled
    assert np.abs(fatrop.plan.inputs - ipopt.plan.inputs).max() < 1e-6 * U_MAX  # (measured 8e-10 N)
    assert np.abs(fatrop.plan.states - ipopt.plan.states).max() < 1e-7
    assert fatrop.plan.value == pytest.approx(ipopt.plan.value, rel=1e-7)


# -- validation ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("arguments", "match"),
    [({"horizon": 0.0}, "MPC.horizon"), ({"horizon": np.inf}, "MPC.horizon"), ({"horizon": "1"}, "MPC.horizon"),
     ({"intervals": 1}, "MPC.intervals"), ({"intervals": 1001}, "MPC.intervals"), ({"intervals": 2.0}, "MPC.intervals"),
     ({"intervals": True}, "MPC.intervals"), ({"u_max": 0.0}, "MPC.u_max"), ({"u_max": None}, "MPC.u_max"),
     ({"u_max": np.inf}, "MPC.u_max"), ({"x_max": -0.5}, "MPC.x_max"), ({"x_max": "0.5"}, "MPC.x_max"),
     ({"solver": "snopt"}, "MPC.solver"), ({"Q": np.eye(3)}, "Q must be"), ({"Q": -np.eye(4)}, "Q must be positive"),
     ({"R": 0.0}, "R must be positive"), ({"R": [1.0, 2.0]}, "MPC.R"), ({"sample_time": 0.0}, "MPC.sample_time"),
     ({"substeps": 0}, "MPC.substeps"), ({"max_iter": 0}, "MPC.max_iter"), ({"tol": 0.0}, "MPC.tol"),
     ({"tol": np.nan}, "MPC.tol"), ({"compiled": "yes"}, "MPC.compiled")],
)  # fmt: skip
def test_every_bad_argument_is_an_input_error_naming_it(arguments, match):
    with pytest.raises(InputError, match=match):
        MPC(**arguments)


def test_params_of_no_plant_is_a_type_error():
    with pytest.raises(InputTypeError):
        MPC(params=[1.0, 1.0, 0.3])


def test_a_bad_state_or_time_at_a_sample_is_an_input_error():
    mpc = MPC(u_max=U_MAX, x_max=X_MAX)
    with pytest.raises(InputError):
        mpc.sample(0.0, [0.0, np.pi, 0.0])
    with pytest.raises(InputError, match=r"MPC\.sample\.t"):
        mpc.sample("now", HANGING)
