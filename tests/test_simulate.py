"""pendulum.simulate: accuracy against an independent SciPy solution, RK4 order, errors, caching."""

import dataclasses
import math
import pickle
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from tests import reference_model as ref

PLANT = (1.0, 1.0, 0.3, 9.81, 1e-4, 1.0 * 0.3**2 / 3)  # Section IV: M, m, l, g, beta, J = m l^2 / 3
GAINS = (2.0, 140.0, 6.0, 60.0, 3.0)  # Section IV: k1, k2, k3, k4, c
X0 = [0.01, math.pi, 0.0, 0.0]
T_GRID = np.linspace(0.0, 20.0, 2001)


@pytest.fixture(scope="module")
def dop853():
    """x_ref -> states on T_GRID of case 1 (x_ref = 0) and case 2 (x_ref = 3): SciPy's DOP853 at
    rtol = atol = 1e-12 on eqs. (1)-(2) and law (9) of tests/reference_model.py; once for the module."""
    references = {}
    for x_ref in (0.0, 3.0):
        rhs = ref.scalar_closed_loop(PLANT, (*GAINS, x_ref))
        solution = solve_ivp(rhs, (0.0, 20.0), X0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=T_GRID)
        assert solution.success
        references[x_ref] = solution.y.T
    return references


def _case_against_dop853(dop853, x_ref: float, tol: float, atol: float | None = None) -> np.ndarray:
    """Max |simulate - DOP853| per state over the 20 s of case 1 (x_ref = 0) or case 2 (x_ref = 3)."""
    atol = tol if atol is None else atol
    controller = pendulum.Unified(k1=2.0, k2=140.0, k3=6.0, k4=60.0, c=3.0, x_ref=x_ref)  # GAINS
    traj = pendulum.simulate(X0, 20.0, controller=controller, method="cvodes", rtol=tol, atol=atol, n_points=2001)
    np.testing.assert_array_equal(traj.t, T_GRID)
    return np.abs(traj.states - dop853[x_ref]).max(axis=0)


@pytest.mark.slow
@pytest.mark.parametrize("x_ref", [0.0, 3.0], ids=["case1", "case2"])
def test_cvodes_at_1e10_agrees_with_dop853_positions_to_1e6_velocities_to_5e5(dop853, x_ref):
    # The issue asked for 1e-6 in every state at rtol = atol = 1e-10.  CVODES (BDF) meets it for x and
    # theta, not for the velocities (measured 1.5e-5 m/s, 2.6e-5 rad/s in case 1, largest in the ~30 ms
    # kick at t ~ 0.97 s).  In case 1 atol is what limits it: the swing-up grows out of a deviation from
    # the hanging equilibrium that starts near zero, so atol = 1e-10 is a loose relative tolerance there,
    # and the unstable growth (eigenvalues up to +122 1/s at theta = pi) amplifies it (atol = 1e-12 alone:
    # 7.2e-7); in case 2 it is rtol (rtol = atol = 1e-11: 1.0e-7).  See the next test.
    error = _case_against_dop853(dop853, x_ref, 1e-10)
    assert error[:2].max() < 1e-6, f"max error per state {error}"
    assert error[2:].max() < 5e-5, f"max error per state {error}"


@pytest.mark.slow
@pytest.mark.parametrize("x_ref", [0.0, 3.0], ids=["case1", "case2"])
def test_cvodes_at_rtol_1e11_atol_1e12_agrees_with_dop853_to_1e6_in_every_state(dop853, x_ref):
    # One decade more on each tolerance is enough in both cases (measured 4.1e-7 and 3.5e-8); one decade on
    # rtol alone is not (case 1 at rtol = atol = 1e-11: 3.3e-6), nor is atol alone (case 2 at atol = 1e-12: 1.9e-6).
    error = _case_against_dop853(dop853, x_ref, 1e-11, atol=1e-12)
    assert error.max() < 1e-6, f"max error per state {error}"


@pytest.mark.slow
@pytest.mark.parametrize("x_ref", [0.0, 3.0], ids=["case1", "case2"])
def test_cvodes_at_1e12_agrees_with_dop853_to_1e6_in_every_state(dop853, x_ref):
    error = _case_against_dop853(dop853, x_ref, 1e-12)
    assert error.max() < 1e-6, f"max error per state {error}"


def test_rk4_single_run_error_shrinks_sixteenfold_when_the_step_halves():
    # fourth order: the error against a tight CVODES reference falls by ~2^4 per halving of dt
    x0 = [0.01, math.pi, 0.0, 0.0]
    reference = pendulum.simulate(x0, 5.0, rtol=1e-12, atol=1e-12, n_points=51).states
    errors = [
        np.abs(pendulum.simulate(x0, 5.0, method="rk4", dt=dt, n_points=51).states - reference).max()
        for dt in (4e-3, 2e-3)
    ]
    assert 12 < errors[0] / errors[1] < 20, errors


def test_trajectory_force_is_law_9_at_each_output_time():
    controller = pendulum.Unified(x_ref=0.5)
    traj = pendulum.simulate([0.2, 2.0, 0.1, -0.3], 3.0, controller=controller, n_points=301)
    expected = ref.unified_force(traj.states, [*GAINS, 0.5])  # law (9), tests/reference_model.py
    np.testing.assert_allclose(traj.u, expected, rtol=1e-12, atol=1e-9)


def test_trajectory_force_is_evaluated_once_on_first_read_and_of_the_simulated_states():
    traj = pendulum.simulate([0.2, 2.0, 0.1, -0.3], 3.0, n_points=301)
    expected = ref.unified_force(traj.states, [*GAINS, 0.0])  # law (9), tests/reference_model.py
    assert callable(traj.__dict__["_u"])  # not evaluated yet
    copied = pickle.loads(pickle.dumps(traj))  # pickling evaluates it
    with pytest.raises(ValueError, match="read-only"):  # the force is that of the run: its states cannot change
        traj.states[:, 1] += 1.0
    with pytest.raises(ValueError, match="read-only"):
        traj.t[0] = 1.0
    np.testing.assert_allclose(traj.u, expected, rtol=1e-12, atol=1e-9)
    assert traj.u is traj.u
    np.testing.assert_array_equal(copied.u, traj.u)
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.u = np.zeros(301)


def test_theta_is_continuous_and_case_1_ends_one_full_turn_from_the_start():
    traj = pendulum.simulate([0.01, math.pi, 0, 0], 20.0)
    assert np.abs(np.diff(traj.theta)).max() < 0.2  # no 2 pi jumps
    assert traj.theta[-1] == pytest.approx(2 * math.pi, abs=1e-2)
    assert traj.theta_wrapped[-1] == pytest.approx(0.0, abs=1e-2)


def test_output_grid_starts_at_x0_and_ends_at_t_final():
    traj = pendulum.simulate([0.0, 0.3, 0.0, 0.0], 2.5, n_points=11)
    np.testing.assert_array_equal(traj.t, np.linspace(0, 2.5, 11))
    np.testing.assert_array_equal(traj.states[0], [0.0, 0.3, 0.0, 0.0])


def test_upright_equilibrium_at_x_ref_stays_put():
    traj = pendulum.simulate([3.0, 0.0, 0.0, 0.0], 5.0, controller=pendulum.Unified(x_ref=3.0))
    np.testing.assert_allclose(traj.states, np.tile([3.0, 0.0, 0.0, 0.0], (traj.t.size, 1)), atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(x0=[0.0, 1.0, 0.0]), r"x0 must have shape \(4,\)"),
        (dict(x0=[[0.0, 1.0, 0.0, 0.0]]), r"x0 must have shape \(4,\)"),
        (dict(x0=[0.0, float("nan"), 0.0, 0.0]), "x0 contains NaN"),
        (dict(x0=["a", 0, 0, 0]), "x0 must be an array of real numbers"),
        (dict(t_final=0.0), "t_final must be positive"),
        (dict(t_final=-1.0), "t_final must be positive"),
        (dict(t_final=float("inf")), "must be finite"),
        (dict(method="rk4", dt=0.0), "dt must be positive"),
        (dict(method="rk4", dt=-1e-3), "dt must be positive"),
        (dict(n_points=1), "n_points must be an integer >= 2"),
        (dict(n_points=10.5), "n_points must be an integer >= 2"),
        (dict(method="euler"), "unknown method 'euler'"),
        (dict(rtol=0.0), "rtol must be positive"),
        (dict(method="rk4", rtol=1e-6), "rtol applies to the adaptive methods only; method='rk4' would ignore it"),
        (dict(dt=1e-3), "dt applies to fixed-step method='rk4' only; method='auto' would ignore it"),
        (dict(method="compiled"), "method='compiled' is now called 'rk4'"),
        (dict(x0=[0.0, 1e17, 0.0, 0.0]), "wrap it into"),
        (dict(n_points=10**9), "more than the limit"),
        (dict(t_final=1e9, method="rk4"), "RK4 steps, more than the limit"),
        (dict(max_steps="x"), "max_steps must be a positive integer"),
        (dict(max_steps=float("inf")), "max_steps must be a positive integer"),
    ],
)
def test_bad_input_raises_value_error_naming_the_problem(kwargs, message):
    arguments = dict(x0=[0.01, math.pi, 0.0, 0.0], t_final=1.0) | kwargs
    x0, t_final = arguments.pop("x0"), arguments.pop("t_final")
    with pytest.raises(ValueError, match=message):
        pendulum.simulate(x0, t_final, **arguments)


@pytest.mark.parametrize("method", ["auto", "dop853", "bdf", "cvodes", "rk4"])
def test_a_finite_time_blow_up_ends_the_run_and_says_when(method):
    # c < 0 turns the coupled dissipation into a cubic positive feedback: finite-time blow-up
    traj = pendulum.simulate([0.01, math.pi, 0, 0], 20.0, controller=pendulum.Unified(c=-100.0), method=method)
    assert traj.status in ("diverged", "non-finite", "failed") and not traj.success, traj.message
    assert 0.0 < traj.info["t_reached"] < 1.0 and traj.t[-1] == traj.info["t_reached"]
    assert f"at t = {traj.info['t_reached']:.6g} s of 20 s" in traj.message, traj.message


def test_cvodes_integrator_is_built_once_per_configuration():
    # the cache of the module pendulum.simulate runs in (the doctest collection of _single.py can import a
    # second copy of that module under --import-mode=importlib, with a cache of its own)
    from pendulum.simulation._methods.cvodes import _cvodes as cvodes

    cvodes.cache_clear()
    for x_ref in (0.0, 1.0, 2.0):  # gains and states are parameters, not part of the configuration
        pendulum.simulate(
            [0.01, math.pi, 0, 0], 1.0, controller=pendulum.Unified(x_ref=x_ref), n_points=11, method="cvodes"
        )
    assert cvodes.cache_info().misses == 1
    pendulum.simulate([0.01, math.pi, 0, 0], 1.0, n_points=12, method="cvodes")
    assert cvodes.cache_info().misses == 2


def test_rk4_step_divides_the_output_interval_and_never_exceeds_dt():
    traj = pendulum.simulate([0.01, math.pi, 0, 0], 1.0, method="rk4", dt=0.003, n_points=11)
    assert traj.info["h"] <= 0.003
    assert traj.info["steps"] * traj.info["h"] == pytest.approx(1.0, rel=1e-12)


def test_simulation_path_never_imports_sympy():
    code = "import sys, pendulum; pendulum.simulate([0.01, 3.14, 0, 0], 1.0); print('sympy' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"


def test_the_default_method_is_auto_with_a_compiler_and_cvodes_without(monkeypatch):
    from pendulum.simulation import _adaptive

    assert pendulum.simulate([0.0, 0.3, 0.0, 0.0], 0.5, n_points=6).method == "auto"
    monkeypatch.setattr(_adaptive, "find_compiler", lambda: None)
    with pytest.warns(RuntimeWarning, match="no C compiler .* the default method is 'cvodes' instead of 'auto'"):
        assert pendulum.simulate([0.0, 0.3, 0.0, 0.0], 0.5, n_points=6).method == "cvodes"
    with pytest.warns(RuntimeWarning, match="no C compiler"):  # the batch, the same default
        assert pendulum.simulate_batch([0.0, 0.3, 0.0, 0.0], 0.5).method == "cvodes"


def test_the_trajectory_constructor_takes_exactly_the_dataclass_fields_with_their_defaults():
    # Trajectory writes its own __init__ (for speed): it must stay the one the dataclass fields declare.
    import inspect

    parameters = inspect.signature(pendulum.Trajectory.__init__).parameters
    declared = {f.name: f for f in dataclasses.fields(pendulum.Trajectory)}
    assert list(parameters)[1:] == list(declared)
    for name, f in declared.items():
        default = parameters[name].default
        if f.default_factory is not dataclasses.MISSING:
            assert default is None, name  # None stands for a fresh one
        elif f.default is dataclasses.MISSING:
            assert default is inspect.Parameter.empty, name
        else:
            assert default == f.default, name
