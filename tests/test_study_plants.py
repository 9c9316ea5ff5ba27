"""The studies on every plant: a Furuta basin against SciPy on the independent model, the other plants' studies,
``pendulum study ... --plant``, and the cart-pole's Datasets as they were.

The Furuta basin is re-derived cell by cell from ``scipy.integrate.solve_ivp`` (DOP853) on the Furuta model of
tests/reference_plants.py (derived there from scratch with sympy.physics.mechanics), with the law of
:class:`pendulum.FurutaUnified` written out here from its docstring; the success rule (final state within the
:class:`pendulum.Tolerance` of upright at ``phi_ref``, never beyond the runaway bound) is applied to that
reference.  Cells whose reference ends within a factor of two of a threshold are left out: there no tolerance
decides the outcome robustly.  (The LQR is not used there: its closed loop on the QUBE-Servo 2 has a pole at
-1.4e4 1/s, too stiff for an explicit reference in the time budget.)
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.cli import main
from pendulum.errors import InputError, InputTypeError
from pendulum.studies import (
    DEFAULT_BOX,
    PAPER_START,
    PLANE_RANGES,
    RUN_VARIABLES,
    VARIABLE_PARAMS,
    RunSettings,
    basin,
    basin_monte_carlo,
    limits,
    robustness,
)
from pendulum.studies._plants import (
    default_box,
    default_plane,
    default_vary,
    hanging_start,
    plane_ranges,
    state_coords,
    variable_params,
)
from tests.reference_plants import FURUTA_PARAMS, furuta_rhs

FURUTA = pendulum.plant("furuta")
DOUBLE = pendulum.plant("double_cartpole")
CARTPOLE = pendulum.plant("cartpole")


def _furuta_law(law: pendulum.FurutaUnified):
    """``tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot``, as documented."""

    def tau(state) -> float:
        phi, theta, phidot, thetadot = state
        return (
            law.k1 * (phi - law.phi_ref)
            - law.k2 * math.sin(theta)
            + (law.k3 - law.c * thetadot**2) * phidot
            - law.k4 * thetadot
        )

    return tau


def _reference_outcome(x0, t_final: float, params, law, tolerance: pendulum.Tolerance) -> tuple[bool, float, float]:
    """(success, margin, final error) of one Furuta run by SciPy on the independent model: margin is the largest
    ratio of a final error to its threshold (success: <= 1), the final error the largest of them (max norm); a
    run past the runaway bound is a failure far from it (final error NaN)."""
    values = {name: getattr(params, name) for name in FURUTA_PARAMS}
    tau = _furuta_law(law)

    def runaway(t, state):  # |phi - phi_ref| or |phidot| beyond the bound: the study stops such a run
        return tolerance.runaway - max(abs(state[0] - law.phi_ref), abs(state[2]))

    runaway.terminal = True
    solution = solve_ivp(
        lambda t, state: furuta_rhs(state, tau(state), values), (0.0, t_final), x0, method="DOP853",
        rtol=1e-9, atol=1e-10, events=runaway,
    )  # fmt: skip
    assert solution.status in (0, 1), solution.message
    if solution.status == 1:
        return False, math.inf, math.nan
    phi, theta, phidot, thetadot = solution.y[:, -1]
    wrapped = (theta + math.pi) % (2 * math.pi) - math.pi
    errors = np.array([abs(phi - law.phi_ref), abs(wrapped), abs(phidot), abs(thetadot)])
    margin = float(np.max(errors / [tolerance.x, tolerance.theta, tolerance.xdot, tolerance.thetadot]))
    return margin <= 1.0, margin, float(errors.max())


def test_a_furuta_basin_agrees_cell_by_cell_with_scipy_on_the_independent_model():
    params, law = FURUTA.Params(), pendulum.FurutaUnified()
    settings = RunSettings(t_final=5.0, params=params, controller=law)
    ranges = {"theta0": (-2.5, 2.5), "thetadot0": (-8.0, 8.0)}
    ds = basin((5, 5), ranges=ranges, settings=settings, progress=False)
    assert ds.success.dims == ("theta0", "thetadot0") and ds.attrs["plant_name"] == "furuta"
    decided, outcomes = 0, set()
    for theta0 in ds.theta0.values:
        for thetadot0 in ds.thetadot0.values:
            start = [0.0, theta0, 0.0, thetadot0]
            expected, margin, error = _reference_outcome(start, 5.0, params, law, settings.tolerance)
            cell = ds.sel(theta0=theta0, thetadot0=thetadot0)
            if error < 10.0:  # the final state too, to 1 % (one that ends spinning far away: only its verdict)
                assert cell.final_error.item() == pytest.approx(error, rel=1e-2, abs=1e-4), start
            if 0.5 < margin < 2.0:  # on a basin boundary: no tolerance decides it robustly
                continue
            assert bool(cell.success) == expected, (start, margin, cell.status.item())
            decided += 1
            outcomes.add(expected)
    assert decided >= 15 and outcomes == {True, False}  # most cells decided, and both outcomes among them


def test_a_double_cartpole_lqr_basin_monte_carlo_near_upright_converges():
    params = DOUBLE.Params()
    settings = RunSettings(t_final=5.0, params=params, controller=pendulum.LQR(params=params))
    small = {name: (-0.05, 0.05) for name in state_coords(DOUBLE)}
    ds = basin_monte_carlo(12, box=small, seed=4, settings=settings, progress=False)
    assert [name for name in ds.coords if name != "sample"] == ["x0", "theta10", "theta20", "xdot0", "theta1dot0",
                                                                "theta2dot0"]  # fmt: skip
    assert ds.attrs["success_rate"] == 1.0 and (ds.status == "converged").all()
    assert ds.attrs["plant_name"] == "double_cartpole"
    # every sample is an independent single run with the same outcome
    starts = np.stack([ds[name].values for name in state_coords(DOUBLE)], axis=1)
    for start in starts[:3]:
        assert pendulum.simulate(start, 5.0, params=params, controller=settings.controller).status == "converged"


def test_robustness_on_furuta_varies_its_own_parameters_and_each_plant_agrees_with_a_single_run():
    params, law = FURUTA.Params(), pendulum.FurutaUnified()
    settings = RunSettings(t_final=10.0, params=params, controller=law)
    ds = robustness(2, spread=0.2, settings=settings, progress=False)
    assert ds.success.dims == ("m_p", "l_p", "L_r") == default_vary(FURUTA)
    assert np.allclose(ds.m_p.values, params.m_p * np.array([0.8, 1.2]))
    assert ds.m_p.attrs["units"] == "kg" and ds.peak_force.attrs["units"] == "N m"
    assert np.allclose(ds.attrs["x0"], [0.01, math.pi, 0.0, 0.0])  # hanging, the arm 0.01 rad off
    for m_p in ds.m_p.values:
        for L_r in ds.L_r.values:
            cell = ds.sel(m_p=m_p, l_p=ds.l_p.values[1], L_r=L_r)
            plant = FURUTA.Params(**{**vars(params), "m_p": float(m_p), "l_p": float(ds.l_p.values[1]),
                                     "L_r": float(L_r)})  # fmt: skip
            # the same integration settings: a swing-up from hanging is sensitive to them (not to the batching)
            run = pendulum.simulate(hanging_start(FURUTA), 10.0, params=plant, controller=law, rtol=settings.rtol,
                                    atol=settings.atol)  # fmt: skip
            assert cell.status.item() == run.status
            assert bool(cell.admissible) == bool(pendulum.is_admissible(params=plant, controller=law))


def test_robustness_on_furuta_rejects_the_cartpoles_parameters_and_its_rod_rule():
    settings = RunSettings(t_final=1.0, params=FURUTA.Params(), controller=pendulum.FurutaUnified())
    with pytest.raises(InputError, match="unknown parameter 'M'; expected some of m_p, l_p, J_p, L_r, J_r, b_r, b_p"):
        robustness(2, vary=("M",), settings=settings, progress=False)
    with pytest.raises(InputError, match="rod rule J = m l\\^2/3 is the cart-pole's"):
        robustness(2, rod_inertia=True, settings=settings, progress=False)


def test_limits_on_furuta_bound_the_arm_angle():
    params, law = FURUTA.Params(), pendulum.FurutaUnified()
    settings = RunSettings(t_final=5.0, params=params, controller=law)
    ds = limits([1.0], [0.5, math.inf], shape=2, optimal_horizon=None, settings=settings, progress=False)
    assert ds.x_max.attrs["units"] == "rad" and ds.u_max.attrs["units"] == "N m"
    bounded, free = ds.sel(x_max=0.5, u_max=1.0), ds.sel(x_max=math.inf, u_max=1.0)
    single = pendulum.simulate(hanging_start(FURUTA), 5.0, params=params, controller=law, u_max=1.0, x_max=0.5)
    assert bounded.hanging_status.item() == single.status == "off-track"
    assert bounded.hanging_peak_x.item() == pytest.approx(0.5, abs=1e-6)  # stopped on the arm's bound
    assert free.hanging_peak_x.item() > 0.5  # the same swing-up, unbounded, goes further
    assert float(np.abs(single.states[:, 0]).max()) <= 0.5 + 1e-6


def test_study_basin_plant_furuta_runs_from_the_command_line(capsys):
    argv = ["study", "basin", "--plant", "furuta", "--controller", "lqr", "--grid", "3x3", "--t-final", "2", "--json",
            "--quiet"]  # fmt: skip
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    params = FURUTA.Params()
    settings = RunSettings(t_final=2.0, params=params, controller=pendulum.LQR(params=params))
    expected = basin((3, 3), settings=settings, progress=False)
    assert report["plant_name"] == "furuta" and report["controller"] == "lqr" and report["runs"] == 9
    assert report["success_rate"] == expected.attrs["success_rate"]
    assert report["counts"] == json.loads(expected.attrs["counts"])


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--plant", "pendulum9"], "--plant: unknown plant 'pendulum9'; the plants are 'cartpole', 'double_cartpole'"),
        (["--plant", "furuta", "--params", "M=2"], "--params: unknown name 'M'; expected one of m_p, l_p"),
        (["--plant", "double_cartpole", "--controller", "energy-lqr"], "for --plant double_cartpole choose lqr"),
        (["--plant", "furuta", "--controller", "unified"], "choose lqr or energy-lqr or furuta-unified"),
        (["--controller", "lqr"], "--controller lqr is not a controller of the cartpole plant; choose unified or"),
        (["--plant", "furuta", "--plane", "x0,theta0"], "expected two of phi0, theta0, phidot0, thetadot0"),
    ],
)
def test_study_plant_options_are_one_line_errors_that_list_the_choices(argv, words, capsys):
    assert main(["study", "basin", "--grid", "2x2", *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("params", "controller", "words"),
    [
        (lambda: FURUTA.Params(), lambda: pendulum.Unified(), ("'cartpole' plant", "'furuta' plant")),
        (lambda: pendulum.Params(), lambda: pendulum.FurutaUnified(), ("'furuta' plant", "'cartpole' plant")),
        (lambda: DOUBLE.Params(), lambda: pendulum.LQR(params=FURUTA.Params()), ("'furuta'", "'double_cartpole'")),
    ],
)
def test_a_controller_of_another_plant_in_run_settings_is_an_error_naming_both(params, controller, words):
    with pytest.raises(InputTypeError) as error:
        RunSettings(params=params(), controller=controller())
    assert all(word in str(error.value) for word in words)


def test_the_plant_rules_give_the_cartpoles_constants_and_the_furutas_names():
    assert plane_ranges(CARTPOLE) == PLANE_RANGES and default_box(CARTPOLE) == DEFAULT_BOX
    assert tuple(hanging_start(CARTPOLE)) == PAPER_START
    assert variable_params(CARTPOLE) == VARIABLE_PARAMS and default_vary(CARTPOLE) == ("M", "m", "l")
    assert state_coords(FURUTA) == ("phi0", "theta0", "phidot0", "thetadot0")
    assert default_plane(FURUTA) == ("theta0", "thetadot0") and default_plane(DOUBLE) == ("theta10", "theta1dot0")
    ranges = plane_ranges(FURUTA)
    assert ranges["theta0"] == (-math.pi, math.pi) and ranges["thetadot0"] == (-10.0, 10.0)
    assert ranges["phi0"] == PLANE_RANGES["x0"] and ranges["phidot0"] == PLANE_RANGES["xdot0"]
    assert "g" not in variable_params(FURUTA) and default_vary(FURUTA) == ("m_p", "l_p", "L_r")


def test_the_cartpole_basin_dataset_is_the_direct_batch_of_its_starts():
    settings = RunSettings(t_final=4.0)
    ds = basin((3, 3), settings=settings, progress=False)
    assert set(ds.data_vars) == set(RUN_VARIABLES) and ds.attrs["plant_name"] == "cartpole"
    assert all(ds[name].dims == ("theta0", "thetadot0") for name in RUN_VARIABLES)
    assert {name: ds[name].attrs.get("units", "") for name in RUN_VARIABLES} == RUN_VARIABLES
    assert ds.theta0.attrs == {"units": "rad", "long_name": "initial pendulum angle (0 upright)"}
    theta, thetadot = np.meshgrid(np.linspace(-math.pi, math.pi, 3), np.linspace(-10, 10, 3), indexing="ij")
    x0 = np.zeros((9, 4))
    x0[:, 1], x0[:, 3] = theta.ravel(), thetadot.ravel()
    batch = pendulum.simulate_batch(x0, 4.0, n_points=settings.n_points, rtol=settings.rtol, atol=settings.atol)
    assert ds.status.values.ravel().tolist() == batch.status.tolist()
    assert np.array_equal(ds.t_stop.values.ravel(), batch.info["t_reached"])
    states = np.concatenate([batch.states, batch.final[:, None]], axis=1)
    peak_x = np.nanmax(np.abs(states[:, :, 0]), axis=1)
    assert np.allclose(ds.peak_x.values.ravel(), peak_x, rtol=0, atol=1e-12)
    reached = batch.info["t_reached"] >= 4.0
    wrapped = (batch.final[:, 1] + math.pi) % (2 * math.pi) - math.pi
    error = np.max(np.abs(np.stack([batch.final[:, 0], wrapped, batch.final[:, 2], batch.final[:, 3]])), axis=0)
    assert np.allclose(ds.final_error.values.ravel()[reached], error[reached], rtol=0, atol=1e-9)
    assert np.isnan(ds.final_error.values.ravel()[~reached]).all()
