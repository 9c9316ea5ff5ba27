"""Plants as specifications (issue 19): the Furuta pendulum and the double pendulum on a cart, derived from
their specifications in derive/plants/, against an independent derivation (tests/reference_plants.py,
sympy.physics.mechanics built from the conventions alone), a conservation law and finite differences."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError
from tests import reference_plants as ref

RNG_SEED = 19


def _random_params(plant, rng):
    """Defaults scaled by factors in [0.5, 2] (damping included), so that no coefficient is tested at one value."""
    return plant.Params(**{p.name: p.default * rng.uniform(0.5, 2.0) for p in plant.parameters})


def test_the_plants_are_listed_and_an_unknown_name_lists_them():
    assert list(pendulum.plants()) == ["cartpole", "double_cartpole", "furuta"]
    names = "'cartpole', 'double_cartpole', 'furuta'"
    with pytest.raises(InputError, match=f"unknown plant 'acrobot'; the plants are {names}"):
        pendulum.plant("acrobot")
    furuta, double = pendulum.plant("furuta"), pendulum.plant("double_cartpole")
    assert furuta.state_names == ref.FURUTA_STATE and furuta.input_name == "tau"
    assert tuple(p.name for p in furuta.parameters) == ref.FURUTA_PARAMS
    assert double.state_names == ref.DOUBLE_STATE and double.input_name == "F"
    assert tuple(p.name for p in double.parameters) == ref.DOUBLE_PARAMS
    assert set(double.equilibria) == {"up", "down", "up_down", "down_up"}
    assert pendulum.plant("cartpole").Params is pendulum.Params  # the paper pipeline's own


@pytest.mark.parametrize(
    ("name", "reference"), [("furuta", ref.furuta_rhs), ("double_cartpole", ref.double_cartpole_rhs)]
)
def test_accelerations_equal_an_independent_derivation_at_random_states_inputs_and_plants(name, reference):
    plant, rng = pendulum.plant(name), np.random.default_rng(RNG_SEED)
    n = plant.n_states // 2
    for _ in range(25):
        params = _random_params(plant, rng)
        state = np.concatenate([rng.uniform(-math.pi, math.pi, n), rng.uniform(-3.0, 3.0, n)])
        u = rng.uniform(-2.0, 2.0)
        ours = pendulum.dynamics(state, u, params=params)
        theirs = reference(state, u, dict(zip(ref.FURUTA_PARAMS if name == "furuta" else ref.DOUBLE_PARAMS,
                                              params.vector(), strict=True)))  # fmt: skip
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-10 * np.abs(theirs).max())


def test_the_helpers_reference_values_at_the_documented_points():
    # the values the reference module documents (computed there from its own derivation)
    furuta = pendulum.plant("furuta")
    params = furuta.Params(m_p=0.024, l_p=0.0645, J_p=3.33e-5, L_r=0.085, J_r=5.72e-5, b_r=0.0015, b_p=0.0005, g=9.81)
    np.testing.assert_allclose(
        pendulum.dynamics([0.3, 2.0, -0.5, 1.2], 0.05, params=params), [-0.5, 1.2, 141.718329513385, 40.82640084137],
        rtol=1e-11,
    )  # fmt: skip
    double = pendulum.plant("double_cartpole")
    params = double.Params(M=1, m1=0.5, l1=0.25, L1=0.5, J1=0.01, m2=0.4, l2=0.2, J2=0.008, beta=0.1, b1=0.01,
                           b2=0.02, g=9.81)  # fmt: skip
    np.testing.assert_allclose(
        pendulum.dynamics([0.1, 0.2, -0.3, 0.4, -0.5, 0.6], 1.5, params=params),
        [0.4, -0.5, 0.6, -0.067409204772, 11.476651918571, -26.951937861042], rtol=1e-10,
    )  # fmt: skip


def test_the_cartpole_plant_is_the_paper_pipelines_model():
    cartpole, rng = pendulum.plant("cartpole"), np.random.default_rng(RNG_SEED)
    for _ in range(20):
        params = pendulum.Params(M=rng.uniform(0.5, 2), m=rng.uniform(0.2, 2), l=rng.uniform(0.1, 1),
                                 beta=rng.uniform(0, 1), J=rng.uniform(0, 0.1))  # fmt: skip
        state, u = rng.uniform(-3, 3, 4), rng.uniform(-10, 10)
        ours = np.array(cartpole.dynamics_function(state, u, params.vector()).full()).ravel()
        np.testing.assert_allclose(ours, pendulum.model.dynamics(state, u, params=params), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["cartpole", "furuta", "double_cartpole"])
def test_every_equilibrium_is_at_rest_and_linearises_as_finite_differences_say(name):
    plant = pendulum.plant(name)
    params = plant.Params()
    f = lambda s, u: pendulum.dynamics(s, u, params=params)  # noqa: E731
    for which, point in plant.equilibria.items():
        np.testing.assert_allclose(f(point, 0.0), 0.0, atol=1e-12)
        A, B = plant.linearize(which, params)
        h = 1e-6
        columns = [(f(point + h * e, 0.0) - f(point - h * e, 0.0)) / (2 * h) for e in np.eye(plant.n_states)]
        np.testing.assert_allclose(A, np.column_stack(columns), rtol=1e-6, atol=1e-6 * np.abs(A).max())
        np.testing.assert_allclose(B[:, 0], (f(point, h) - f(point, -h)) / (2 * h), rtol=1e-6, atol=1e-9)


def test_the_upright_equilibria_are_unstable_and_the_hanging_ones_stable_with_damping():
    for name in ("furuta", "double_cartpole"):
        plant = pendulum.plant(name)
        assert plant.open_loop_eigenvalues("up").real.max() > 0
    # hanging, damped: every mode decays except the free coordinate (the arm's angle, the cart's position)
    for name in ("furuta", "double_cartpole"):
        eig = pendulum.plant(name).open_loop_eigenvalues("down")
        assert np.sum(np.abs(eig) < 1e-9) == 1 and (eig.real[np.abs(eig) >= 1e-9] < 0).all(), (name, eig)


def test_energy_is_conserved_over_10_s_of_a_chaotic_double_pendulum_without_input_or_dissipation():
    double = pendulum.plant("double_cartpole")
    params = double.Params(beta=0.0, b1=0.0, b2=0.0)
    f, p = double.dynamics_function, params.vector()
    rhs = lambda _t, s: np.array(f(s, 0.0, p).full()).ravel()  # noqa: E731
    start = np.array([0.0, 2.0, -1.0, 0.0, 0.0, 0.0])
    runs = [solve_ivp(rhs, (0.0, 10.0), start + dx, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
            for dx in (0.0, 1e-9)]  # fmt: skip
    assert all(r.success for r in runs)
    energy = lambda s: float(double.energy_function(s, p))  # noqa: E731
    e0 = energy(start)
    drift = max(abs(energy(s) - e0) for s in runs[0].y.T) / abs(e0)
    assert drift <= 1e-8, drift
    # chaotic: a 1e-9 change of the start has grown by orders of magnitude by the end
    assert np.abs(runs[0].y[:, -1] - runs[1].y[:, -1]).max() > 1e-4


def test_wrong_plants_and_states_are_named():
    furuta = pendulum.plant("furuta")
    with pytest.raises(InputError, match=r"FurutaParams.m_p must be positive \(pendulum mass\), got -1.0"):
        furuta.Params(m_p=-1.0)
    with pytest.raises(InputError, match=r"the 'furuta' plant's state is 4 numbers \[phi, theta, phidot, thetadot\]"):
        pendulum.dynamics([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0, params=furuta.Params())
    with pytest.raises(TypeError, match="the 'cartpole' plant's; this is the 'furuta' plant"):
        furuta.linearize("up", pendulum.Params())
    with pytest.raises(InputError, match="no equilibrium 'sideways'; it has 'up', 'down'"):
        furuta.linearize("sideways")


@pytest.mark.parametrize("name", ["furuta", "double_cartpole"])
def test_the_command_line_prints_the_open_loop_eigenvalues_at_every_equilibrium(name, capsys):
    import json

    from pendulum.cli import main

    assert main(["equilibria", "--plant", name, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["open_loop"]
    plant = pendulum.plant(name)
    assert list(report) == list(plant.equilibria)
    for which, rep in report.items():
        expected = np.linalg.eigvals(plant.linearize(which)[0])  # the eigenvalue computation, here
        got = np.array([complex(re, im) for re, im in rep["eigenvalues"]])
        np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), atol=1e-9)
    assert main(["equilibria", "--plant", name]) == 0
    assert "open loop" in capsys.readouterr().out
    assert main(["equilibria", "--plant", "acrobot"]) == 2
    assert "unknown plant 'acrobot'" in capsys.readouterr().err


SPRING_CARTPOLE = '''"""A cart-pole tied to a wall by a spring of stiffness k (a plant that ships nowhere else)."""

import sympy as sp

from derive.plants import Parameter, PlantSpec, planar_speed2

x, theta, xdot, thetadot = sp.symbols("x theta xdot thetadot", real=True)
M, m, l, g, k = sp.symbols("M m l g k", positive=True)
beta, J = sp.symbols("beta J", nonnegative=True)
F = sp.Symbol("F", real=True)
q, v = (x, theta), (xdot, thetadot)

SPEC = PlantSpec(
    name="spring_cartpole",
    summary="a cart-pole tied to a wall by a spring",
    coordinates=q,
    velocities=v,
    angles=(theta,),
    parameters=(
        Parameter(M, "kg", 1.0, "positive", "cart mass"),
        Parameter(m, "kg", 0.5, "positive", "pendulum mass"),
        Parameter(l, "m", 0.3, "positive", "pivot to the centre of mass"),
        Parameter(g, "m/s^2", 9.81, "positive", "gravity"),
        Parameter(beta, "N s/m", 0.1, "nonnegative", "cart friction"),
        Parameter(J, "kg m^2", 0.015, "nonnegative", "pendulum inertia about its centre of mass"),
        Parameter(k, "N/m", 20.0, "positive", "spring stiffness"),
    ),
    kinetic=M * xdot**2 / 2 + m * planar_speed2((x + l * sp.sin(theta), l * sp.cos(theta)), q, v) / 2
    + J * thetadot**2 / 2,
    potential=m * g * l * (sp.cos(theta) - 1) + k * x**2 / 2,
    dissipation=beta * xdot**2 / 2,
    input=F,
    input_unit="N",
    input_meaning="the force on the cart",
    input_force=(F, 0),
    equilibria={"up": (0, 0), "down": (0, sp.pi)},
)
'''


def test_a_users_own_plant_is_derived_from_its_file_and_loaded(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    spec = tmp_path / "spring_cartpole.py"
    spec.write_text(SPRING_CARTPOLE)
    out = tmp_path / "emitted"
    root = Path(__file__).resolve().parent.parent
    done = subprocess.run(
        [sys.executable, "-m", "derive", "--spec", str(spec), "--out", str(out)], cwd=root, capture_output=True,
        text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    spring = pendulum.load_plant(out / "spring_cartpole.py")
    assert pendulum.plant("spring_cartpole") is spring and spring.input_name == "F"
    params = spring.Params(k=35.0)
    # the spring is a force -k x on the cart: the cart-pole's dynamics under u - k x (a closed form)
    cartpole_params = pendulum.Params(M=1.0, m=0.5, l=0.3, g=9.81, beta=0.1, J=0.015)
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        state, u = rng.uniform(-2, 2, 4), rng.uniform(-5, 5)
        np.testing.assert_allclose(
            pendulum.dynamics(state, u, params=params),
            pendulum.dynamics(state, u - 35.0 * state[0], params=cartpole_params), rtol=1e-12, atol=1e-12,
        )  # fmt: skip
    # hanging, the cart oscillates on its spring: a mode near sqrt(k / (M + m)) rad/s (light damping)
    eig = spring.open_loop_eigenvalues("down", params)
    assert eig.real.max() < 0 and np.abs(eig.imag).max() > 0
    # through simulate under its LQR, against SciPy on the cart-pole's dynamics with the spring's force added
    lqr = pendulum.LQR(params=params, Q=[1, 10, 1, 1], R=0.1)
    run = pendulum.simulate([0.1, 0.2, 0, 0], 4.0, params=params, controller=lqr, n_points=41, rtol=1e-11, atol=1e-11)
    K = lqr.K.ravel()

    def rhs(_t, state):
        return pendulum.dynamics(state, float(-K @ state) - 35.0 * state[0], params=cartpole_params)

    scipy_run = solve_ivp(rhs, (0, 4), [0.1, 0.2, 0, 0], method="DOP853", t_eval=run.t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(run.states, scipy_run.y.T, rtol=0, atol=1e-7)
    assert run.status == "converged" and run.plant is spring
    # and through a study: each cell of a small basin is what a single run from its start says
    from pendulum import studies

    basin = studies.basin((3, 3), settings=studies.RunSettings(params=params, controller=lqr, t_final=4.0),
                          progress=False)  # fmt: skip
    assert basin.attrs["plant_name"] == "spring_cartpole" and basin.success.dims == ("theta0", "thetadot0")
    for theta0 in basin.theta0.values:
        for thetadot0 in basin.thetadot0.values:
            single = pendulum.simulate([0.0, theta0, 0.0, thetadot0], 4.0, params=params, controller=lqr)
            cell = basin.sel(theta0=theta0, thetadot0=thetadot0)
            assert bool(cell.success) == (single.status == "converged"), (theta0, thetadot0, single.status)
    assert bool(basin.success.sel(theta0=0.0, thetadot0=0.0))
    with pytest.raises(InputError, match="exists already"):
        other = tmp_path / "again"
        other.mkdir()
        (other / "spring_cartpole.py").write_text((out / "spring_cartpole.py").read_text())
        pendulum.load_plant(other / "spring_cartpole.py")
    bad = subprocess.run(
        [sys.executable, "-m", "derive", "--spec", str(tmp_path / "missing.py"), "--out", str(out)], cwd=root,
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert bad.returncode == 2 and "no such file" in bad.stderr


@pytest.mark.parametrize("name", ["cartpole", "furuta", "double_cartpole"])
def test_lqr_of_every_plant_solves_the_riccati_equation_and_stabilises_its_linearisation(name):
    from scipy.linalg import solve_continuous_are

    plant = pendulum.plant(name)
    n = plant.n_states
    Q = np.diag(np.linspace(1.0, 10.0, n))
    lqr = pendulum.LQR(params=plant.Params(), Q=Q, R=0.5)
    A, B = plant.linearize("up")
    P = solve_continuous_are(A, B, Q, np.array([[0.5]]))  # a second solver
    np.testing.assert_allclose(lqr.P, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())
    np.testing.assert_allclose(lqr.K, B.T @ P / 0.5, rtol=1e-7, atol=1e-9 * np.abs(lqr.K).max())
    eig = np.linalg.eigvals(A - B @ lqr.K)
    assert eig.real.max() < 0
    np.testing.assert_allclose(np.sort_complex(lqr.closed_loop_eigenvalues), np.sort_complex(eig), rtol=1e-8)
    # the forms control.lqr takes: a (1, 1) R and a diagonal given as a vector
    same = pendulum.LQR(params=plant.Params(), Q=np.diag(Q), R=[[0.5]])
    np.testing.assert_allclose(same.K, lqr.K, rtol=1e-12)
    with pytest.raises(InputError, match=r"LQR\.R must be positive"):
        pendulum.LQR(params=plant.Params(), R=0.0)
    with pytest.raises(InputError, match=rf"Q must be a \({n}, {n}\) matrix"):
        pendulum.LQR(params=plant.Params(), Q=np.eye(n + 1))
