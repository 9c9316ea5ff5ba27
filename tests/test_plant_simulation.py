"""Every plant through the simulators (issue 19, item 3): simulate and simulate_batch take any plant's params and a
controller written for that plant, every method agrees with SciPy's DOP853 on a right-hand side written apart from
the product (tests/reference_plants.py, sympy.physics.mechanics from the conventions alone), and the statuses, the
track limit and the metrics read the plant's own track coordinate and angles."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError, InputTypeError
from pendulum.simulation import compute_metrics
from tests import reference_plants as ref

REFERENCES = {"furuta": ref.furuta_rhs, "double_cartpole": ref.double_cartpole_rhs}
STARTS = {"furuta": [0.0, 0.3, 0.0, 0.0], "double_cartpole": [0.0, 0.1, -0.1, 0.0, 0.0, 0.0]}
WEIGHTS = {"furuta": ([1.0, 10.0, 1.0, 1.0], 50.0), "double_cartpole": ([1.0, 10.0, 10.0, 1.0, 1.0, 1.0], 0.1)}


def _lqr(name: str) -> pendulum.LQR:
    plant = pendulum.plant(name)
    Q, R = WEIGHTS[name]
    return pendulum.LQR(params=plant.Params(), Q=Q, R=R)


def _scipy_closed_loop(name: str, lqr, t_eval: np.ndarray, x_ref: float = 0.0) -> np.ndarray:
    """The LQR loop integrated by SciPy's DOP853 on the reference dynamics, u = -K (state - x_ref e_track)."""
    plant = pendulum.plant(name)
    values = {p.name: p.default for p in plant.parameters}
    K = np.asarray(lqr.K, dtype=float).ravel()
    target = np.zeros(plant.n_states)
    target[0] = x_ref  # the track coordinate of both plants is their first

    def rhs(_t, state):
        return REFERENCES[name](state, float(-K @ (state - target)), values)

    done = solve_ivp(rhs, (0.0, t_eval[-1]), STARTS[name], method="DOP853", t_eval=t_eval, rtol=1e-12, atol=1e-12)
    assert done.success
    return done.y.T


@pytest.mark.parametrize("name", ["furuta", "double_cartpole"])
def test_lqr_balancing_matches_scipy_on_the_independent_dynamics_with_every_method(name):
    plant, lqr = pendulum.plant(name), _lqr(name)
    t = np.linspace(0.0, 5.0, 51)
    reference = _scipy_closed_loop(name, lqr, t)
    for method, options in [
        ("auto", {"rtol": 1e-11, "atol": 1e-11}),
        ("dop853", {"rtol": 1e-11, "atol": 1e-11}),
        ("dopri5", {"rtol": 1e-11, "atol": 1e-11}),
        ("bdf", {"rtol": 1e-10, "atol": 1e-10}),
        ("cvodes", {"rtol": 1e-11, "atol": 1e-11}),
        ("rk4", {"dt": 1e-4}),
        ("rk4-numpy", {"dt": 1e-4}),  # (the Furuta loop has a mode at ~5e3 1/s: RK4 needs h < 5e-4 s)
    ]:
        points = 51 if method != "rk4-numpy" else 6  # numpy's RK4 over the first 0.5 s only (it is slow)
        t_final = float(t[points - 1])
        run = pendulum.simulate(STARTS[name], t_final, params=plant.Params(), controller=lqr, method=method,
                                n_points=points, **options)  # fmt: skip
        assert run.states.shape == (points, plant.n_states)
        np.testing.assert_allclose(run.states, reference[:points], rtol=0, atol=1e-6, err_msg=method)
        assert run.status == ("converged" if points == 51 else "unsettled"), (method, run.message)
    # the force along the run is the law's
    np.testing.assert_allclose(run.u, [lqr.force(s) for s in run.states], rtol=1e-12, atol=1e-12)
    # an RK4 step beyond the loop's stability limit is said to be (the check reads the plant's equilibria)
    if name == "furuta":
        with pytest.warns(pendulum.simulation.AccuracyWarning, match="beyond the stability limit"):
            coarse = pendulum.simulate(
                STARTS[name], 0.1, params=plant.Params(), controller=lqr, method="rk4", dt=1e-3, n_points=11
            )
        assert coarse.status == "inaccurate"


def test_the_double_pendulum_batch_is_its_single_runs_and_scipys():
    plant, lqr = pendulum.plant("double_cartpole"), _lqr("double_cartpole")
    rng = np.random.default_rng(19)
    x0 = np.zeros((6, 6))
    x0[:, 1:3] = rng.uniform(-0.1, 0.1, (6, 2))
    batch = pendulum.simulate_batch(x0, 4.0, params=plant.Params(), controller=lqr, n_points=41, rtol=1e-10,
                                    atol=1e-10)  # fmt: skip
    assert batch.states.shape == (6, 41, 6) and batch.plant is plant
    assert batch.status.tolist() == ["converged"] * 6 or set(batch.status) <= {"converged", "unsettled"}
    for i in (0, 5):
        single = pendulum.simulate(x0[i], 4.0, params=plant.Params(), controller=lqr, n_points=41, rtol=1e-10,
                                   atol=1e-10)  # fmt: skip
        np.testing.assert_array_equal(batch.states[i], single.states)  # the same driver, the same steps
        assert batch.trajectory(i).status == single.status and batch.trajectory(i).params == plant.Params()


def test_per_run_params_of_another_plant_are_checked_by_its_rules():
    plant, lqr = pendulum.plant("furuta"), _lqr("furuta")
    rows = np.tile(plant.Params().vector(), (2, 1))
    rows[1, 0] *= 1.2  # a heavier pendulum
    batch = pendulum.simulate_batch(STARTS["furuta"], 3.0, controller=lqr, params=plant.Params(), plants=rows)
    assert not np.array_equal(batch.final[0], batch.final[1])
    rows[1, 1] = -0.1
    with pytest.raises(InputError, match=r"plants\[1\] l_p must be positive"):
        pendulum.simulate_batch(STARTS["furuta"], 3.0, controller=lqr, params=plant.Params(), plants=rows)


def test_a_controller_for_another_plant_and_a_state_of_the_wrong_length_are_named():
    furuta, double = pendulum.plant("furuta"), pendulum.plant("double_cartpole")
    with pytest.raises(InputTypeError, match=r"'unified' is written for the 'cartpole' plant.*'furuta'"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, params=furuta.Params())
    with pytest.raises(InputTypeError, match=r"'lqr' is written for the 'furuta' plant.*'double_cartpole'"):
        pendulum.simulate_batch([0, 0.1, 0, 0], 1.0, params=double.Params(), controller=_lqr("furuta"))
    with pytest.raises(InputError, match=r"'double_cartpole' plant's state is 6 numbers \[x, theta1"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, params=double.Params(), controller=_lqr("double_cartpole"))
    with pytest.raises(InputError, match=r"x0 must have shape \(6,\) or \(B, 6\)"):
        pendulum.simulate_batch([0, 0.1, 0, 0], 1.0, params=double.Params(), controller=_lqr("double_cartpole"))
    with pytest.raises(InputError, match="theta2 = 1e\\+07 rad is beyond"):
        pendulum.simulate([0, 0, 1e7, 0, 0, 0], 1.0, params=double.Params(), controller=_lqr("double_cartpole"))


def test_a_casadi_law_of_another_plant_is_sized_by_that_plant():
    import casadi as ca

    furuta = pendulum.plant("furuta")
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("k", 4), ca.SX.sym("params", 8)
    law = ca.Function("pd", [state, gains, params], [-ca.dot(gains, state)])
    controller = pendulum.CasadiController(law, [0.0, -1.0, 0.0, -0.1], plant="furuta")
    assert controller.plant is furuta and controller.with_gains([0, -2, 0, -0.1]).plant is furuta
    with pytest.raises(InputError, match=r"sizes 4, k and 6 .*'cartpole'"):
        pendulum.CasadiController(law, [0.0, -1.0, 0.0, -0.1])  # 8 params are not the cart-pole's 6


def test_the_track_limit_bounds_the_plants_track_coordinate_and_is_located_on_its_edge():
    furuta, lqr = pendulum.plant("furuta"), _lqr("furuta")
    free = pendulum.simulate(STARTS["furuta"], 3.0, params=furuta.Params(), controller=lqr, n_points=3001)
    phi = free.coordinate("phi")
    x_max = 0.5 * float(np.abs(phi).max())  # the arm passes it
    limited = pendulum.simulate(STARTS["furuta"], 3.0, params=furuta.Params(), controller=lqr, x_max=x_max)
    assert limited.status == "off-track" and "phi reached the edge" in limited.message
    assert abs(abs(limited.coordinate("phi")[-1]) - x_max) < 1e-9
    first = float(free.t[np.argmax(np.abs(phi) > x_max)])  # the crossing on the 1 ms grid
    assert first - 1e-3 <= limited.t[-1] <= first
    for method, options in (("cvodes", {}), ("rk4", {"dt": 1e-4})):
        other = pendulum.simulate(STARTS["furuta"], 3.0, params=furuta.Params(), controller=lqr, x_max=x_max,
                                  method=method, **options)  # fmt: skip
        assert other.status == "off-track" and abs(other.t[-1] - limited.t[-1]) < 1e-4, method
    with pytest.raises(InputError, match=r"x0: \|phi\| = 1 > x_max = 0.5"):
        pendulum.simulate([1.0, 0.1, 0, 0], 1.0, params=furuta.Params(), controller=lqr, x_max=0.5)


def test_the_status_of_a_double_pendulum_run_reads_both_links():
    double, lqr = pendulum.plant("double_cartpole"), _lqr("double_cartpole")
    # the second link hanging, the first upright: not "converged", whatever the first link does
    stuck = pendulum.simulate([0, 0, math.pi, 0, 0, 0], 0.01, params=double.Params(), controller=lqr)
    assert stuck.status == "unsettled" and "|theta| = 3.1 rad" in stuck.message
    done = pendulum.simulate(STARTS["double_cartpole"], 10.0, params=double.Params(), controller=lqr)
    assert done.status == "converged" and abs(done.coordinate("theta2")[-1]) < 1e-3
    with pytest.raises(InputError, match="no state 'theta'"):
        done.coordinate("theta")


def test_metrics_of_several_pendulum_angles_are_combined_as_documented():
    roles = pendulum.plant("double_cartpole").roles
    t = np.linspace(0.0, 1.0, 11)
    states = np.zeros((11, 6))
    states[:, 1] = np.where(t < 0.25, math.pi, 0.0)  # link 1 up after 0.3 s
    states[:, 2] = np.where(t < 0.65, math.pi, 2 * math.pi)  # link 2 up after 0.7 s, one turn on
    states[:, 5] = np.where(t < 0.65, 3.0, 0.0)
    metrics = compute_metrics(t, states, np.zeros(11), roles=roles)
    assert metrics.swing_up_time == pytest.approx(0.7)  # the later of the two
    assert metrics.turns == 1 and metrics.peak_thetadot == pytest.approx(3.0)
    # each angle alone, as a cart-pole's theta
    one = compute_metrics(t, states[:, [0, 1, 3, 4]], np.zeros(11))
    assert one.swing_up_time == pytest.approx(0.3)
    with pytest.raises(InputError, match=r"states \(N, 6\)"):
        compute_metrics(t, states[:, :4], np.zeros(11), roles=roles)


def test_the_cartpole_through_the_plant_api_is_the_paper_pipeline():
    cartpole = pendulum.plant("cartpole")
    lqr = pendulum.LQR(params=cartpole.Params(), Q=[1, 10, 1, 1], R=0.1)
    assert lqr.gain_names == ("K_x", "K_theta", "K_xdot", "K_thetadot", "x_ref")
    ours = pendulum.simulate([0.1, 0.1, 0, 0], 5.0, params=pendulum.Params(), controller=lqr)
    linear = pendulum.LinearFeedback(lqr.K, x_ref=0.0)
    theirs = pendulum.simulate([0.1, 0.1, 0, 0], 5.0, controller=linear)
    np.testing.assert_allclose(ours.states, theirs.states, rtol=0, atol=1e-9)
    moved = pendulum.simulate([0.1, 0.1, 0, 0], 8.0, controller=lqr.with_gains([*lqr.K.ravel(), 0.3]))
    assert moved.status == "converged" and abs(moved.x[-1] - 0.3) < 1e-3


def test_the_command_line_balances_the_double_pendulum_and_names_its_mistakes(capsys, tmp_path):
    import json

    from pendulum.cli import main

    argv = ["simulate", "--plant", "double_cartpole", "--controller", "lqr", "--x0", "0,0.1,-0.1,0,0,0"]
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "converged" and list(report["final_state"]) == list(
        pendulum.plant("double_cartpole").state_names
    )
    # the LQR the command built is the library's, and its closed loop is stable (an eigenvalue computation)
    lqr = pendulum.LQR(params=pendulum.plant("double_cartpole").Params())
    np.testing.assert_allclose(report["K"], lqr.K.ravel(), rtol=1e-12)
    assert max(re for re, _ in report["closed_loop_eigenvalues"]) < 0
    figure = tmp_path / "double.png"
    assert main([*argv, "--plot", str(figure)]) == 0 and figure.stat().st_size > 0
    assert "converged" in capsys.readouterr().out
    for wrong, message in [
        (["--x0", "0,0.1,0,0"], "--x0: expected 6 comma-separated numbers x,theta1,theta2"),
        (["--params", "m=1"], "--params: unknown name 'm'; expected one of M, m1"),
        (["--k1", "3"], "--k1 is a gain of law (9)"),
        (["--plant", "acrobot"], "--plant: unknown plant 'acrobot'"),
    ]:
        assert main([*argv, *wrong]) == 2
        assert message in capsys.readouterr().err
    assert main(["simulate", "--plant", "furuta", "--controller", "unified", "--x0", "0,0.1,0,0"]) == 2
    assert "for --plant furuta use lqr" in capsys.readouterr().err
