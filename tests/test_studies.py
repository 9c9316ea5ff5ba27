"""pendulum.studies: every study checked against facts it did not compute itself.

The references: CVODES at 1e-10 (pendulum.simulate), SciPy's DOP853 on a
right-hand side written here from eqs. (1)-(2) and law (9) (cross-checked
against tests/reference_model.py), closed-form quartic Routh-Hurwitz on the
characteristic polynomial of a finite-difference Jacobian of that right-hand
side, and published values of the Wilson interval.
"""

import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

import pendulum
from pendulum import Params, Tolerance, Unified
from pendulum.errors import InputError, InputTypeError
from pendulum.studies import (
    RunSettings,
    basin,
    basin_monte_carlo,
    limits,
    load,
    robustness,
    robustness_monte_carlo,
    save,
    smallest_force,
    wilson_interval,
)
from tests import reference_model

TOL = Tolerance()
OUTPUT_DT = 0.02  # the studies' default output grid: swing-up times are resolved to it
HANGING = [0.01, math.pi, 0.0, 0.0]


rhs = reference_model.scalar_closed_loop  # eqs. (1)-(2) under law (9), one state at a time


def test_the_test_rhs_equals_the_reference_model(rng):
    p, k = reference_model.random_params(rng, 20), reference_model.random_gains(rng, 20)
    s = reference_model.random_states(rng, 20)
    expected = reference_model.closed_loop(s, k, p)
    got = np.array([rhs(p[i], k[i])(0.0, s[i]) for i in range(20)])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def scipy_run(x0, t_final, u_max=None, tol=1e-10):
    """DOP853 to t_final (stopped on runaway) -> (success, swing-up time, distance of the end from the thresholds)."""
    gains = Unified().vector()
    f = rhs(Params().vector(), gains, u_max)

    def runaway(_t, s):
        return TOL.runaway - max(abs(s[0] - gains[5]), abs(s[2]))

    runaway.terminal = True
    t_eval = np.linspace(0.0, t_final, round(t_final / 0.001) + 1)
    sol = solve_ivp(f, (0.0, t_final), x0, method="DOP853", rtol=tol, atol=tol, t_eval=t_eval, events=runaway)
    if sol.status == 1:  # ran away
        return False, math.nan, math.inf
    x, th, xd, thd = sol.y[:, -1]
    phi = (th + math.pi) % (2 * math.pi) - math.pi
    ratio = max(abs(x - gains[5]) / TOL.x, abs(phi) / TOL.theta, abs(xd) / TOL.xdot, abs(thd) / TOL.thetadot)
    wrapped = (sol.y[1] + np.pi) % (2 * np.pi) - np.pi
    outside = np.flatnonzero(np.abs(wrapped) >= np.pi / 2)
    swing = 0.0 if outside.size == 0 else sol.t[outside[-1] + 1] if outside[-1] + 1 < sol.t.size else math.nan
    return ratio <= 1.0, swing, ratio


def test_basin_at_the_paper_start_agrees_with_cvodes_at_1e_10():
    ds = basin((3, 3), base_state=(0.01, 0.0, 0.0, 0.0), settings=RunSettings(t_final=30.0), progress=False)
    cell = ds.sel(theta0=math.pi, thetadot0=0.0)
    ref = pendulum.simulate(HANGING, 30.0, method="cvodes", rtol=1e-10, atol=1e-10, n_points=30001)
    end = ref.states[-1]
    phi = pendulum.wrap_angle(end[1])
    converged = (
        abs(end[0]) <= TOL.x and abs(phi) <= TOL.theta and abs(end[2]) <= TOL.xdot and abs(end[3]) <= TOL.thetadot
    )
    assert bool(cell.success) and bool(converged)
    # swing-up time on the 0.02 s grid vs on the 1 ms grid: at most one output step later, never earlier
    swing = ref.metrics().swing_up_time
    assert swing - 1e-3 <= float(cell.swing_up_time) <= swing + OUTPUT_DT + 1e-9
    assert float(cell.peak_x) == pytest.approx(np.abs(ref.x).max(), rel=0.02)


def test_basin_cells_agree_success_for_success_with_an_independent_scipy_integration(rng):
    t_final = 20.0
    ds = basin((9, 9), settings=RunSettings(t_final=t_final), progress=False)
    ok = ds.success.values
    # cells next to a cell of the other verdict lie within a grid step of a basin boundary: excluded
    padded = np.pad(ok, 1, mode="edge")
    same = np.ones_like(ok)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            same &= padded[1 + di : 10 + di, 1 + dj : 10 + dj] == ok
    interior = np.argwhere(same)
    picks = interior[rng.choice(len(interior), size=min(30, len(interior)), replace=False)]
    compared = 0
    for i, j in picks:
        theta0, thetadot0 = float(ds.theta0[i]), float(ds.thetadot0[j])
        success, swing, ratio = scipy_run([0.0, theta0, 0.0, thetadot0], t_final)
        if 0.5 <= ratio <= 2.0:  # the end state near a threshold: no integrator decides it robustly
            continue
        compared += 1
        assert bool(ok[i, j]) == success, (theta0, thetadot0, ratio)
        if success:
            assert swing - 1e-3 <= float(ds.swing_up_time[i, j]) <= swing + OUTPUT_DT + 1e-6
    assert compared >= 20
    assert 0 < ok.mean() < 1 or ok.all()


def hurwitz_quartic(a):
    """s^4 + a1 s^3 + a2 s^2 + a3 s + a4 has all roots in Re < 0 (Routh-Hurwitz, closed form)."""
    _, a1, a2, a3, a4 = a
    return bool(min(a1, a2, a3, a4) > 0 and a1 * a2 > a3 and a1 * a2 * a3 > a3 * a3 + a1 * a1 * a4)


def fd_jacobian(f, state, h=1e-6):
    state = np.asarray(state, dtype=float)
    return np.column_stack(
        [(np.array(f(0, state + h * e)) - np.array(f(0, state - h * e))) / (2 * h) for e in np.eye(4)]
    )


def test_robustness_admissible_equals_routh_hurwitz_of_the_fd_jacobian_at_random_plants():
    controller = Unified(k2=45.0)  # near the k2 bound (40.1 at the nominal plant): plants fall on both sides
    settings = RunSettings(controller=controller, t_final=1.0)
    ds = robustness_monte_carlo(40, spread=0.6, seed=7, settings=settings, progress=False)
    verdicts = []
    for k in range(ds.sizes["sample"]):
        M, m, l = float(ds.M[k]), float(ds.m[k]), float(ds.l[k])
        plant = Params(M=M, m=m, l=l, J=m * l * l / 3)
        f = rhs(plant.vector(), controller.vector())
        a = np.real(np.poly(np.linalg.eigvals(fd_jacobian(f, [0.0, 0.0, 0.0, 0.0]))))
        down_unstable = np.linalg.eigvals(fd_jacobian(f, [0.0, math.pi, 0.0, 0.0])).real.max() > 0
        expected = hurwitz_quartic(a) and down_unstable
        assert bool(ds.admissible[k]) == expected, (M, m, l, a)
        verdicts.append(expected)
    assert any(verdicts) and not all(verdicts)


def test_robustness_reports_rates_and_disagreements_consistently():
    settings = RunSettings(controller=Unified(k2=45.0), t_final=20.0)
    ds = robustness(2, vary=("M", "l"), spread=0.5, settings=settings, progress=False)
    adm, ok = ds.admissible.values, ds.success.values
    assert ds.attrs["admissible_rate"] == adm.mean() and ds.attrs["success_rate"] == ok.mean()
    assert ds.attrs["admissible_but_fails"] == np.count_nonzero(adm & ~ok)
    assert ds.attrs["succeeds_not_admissible"] == np.count_nonzero(ok & ~adm)


def test_a_force_limit_of_1e6_newton_equals_the_unsaturated_basin():
    settings = RunSettings(t_final=10.0)
    free = basin(3, settings=settings, progress=False)
    clipped = basin(3, settings=settings.replace(u_max=1e6), progress=False)
    assert (free.status.values == clipped.status.values).all()
    for name in ("swing_up_time", "peak_force", "peak_x", "final_error"):
        np.testing.assert_allclose(clipped[name], free[name], rtol=1e-6, atol=1e-9)


def test_a_force_limit_of_1_newton_fails_the_swing_up_from_hanging():
    ds = limits([1.0], [math.inf], shape=1, optimal_horizon=None, settings=RunSettings(t_final=20.0), progress=False)
    assert not bool(ds.hanging_success.item())
    assert float(ds.hanging_peak_force.item()) <= 1.0


def test_limits_at_one_force_limit_agree_with_scipy_on_the_clipped_rhs():
    u_max = 60.0
    ds = limits([u_max], [math.inf], shape=1, optimal_horizon=None, settings=RunSettings(t_final=30.0), progress=False)
    success, swing, ratio = scipy_run(HANGING, 30.0, u_max=u_max)
    assert not 0.5 <= ratio <= 2.0
    assert bool(ds.hanging_success.item()) == success
    if success:
        assert swing - 1e-3 <= float(ds.hanging_swing_up_time.item()) <= swing + OUTPUT_DT + 1e-6
    assert float(ds.hanging_peak_force.item()) == pytest.approx(u_max)


def test_a_track_limit_makes_runs_that_leave_it_off_track_and_failed():
    ds = basin(3, settings=RunSettings(t_final=10.0, x_max=0.05), progress=False)
    far = ds.peak_x.values >= 0.05 - 1e-9
    assert far.any() and (ds.peak_x.values <= 0.05 + 1e-9).all()
    assert (ds.status.values[far] == "off-track").all() and not ds.success.values[far].any()


@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_identical_dataset():
    distributed = pytest.importorskip("dask.distributed")
    local = basin((4, 3), settings=RunSettings(t_final=5.0), progress=False)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        settings = RunSettings(t_final=5.0, chunk_size=5)
        remote = basin((4, 3), settings=settings, executor=client.get_executor(), progress=False)
    xr.testing.assert_identical(local, remote)


def test_chunking_does_not_change_the_result():
    settings = RunSettings(t_final=5.0)
    xr.testing.assert_identical(
        basin((3, 4), settings=settings, progress=False),
        basin((3, 4), settings=settings.replace(chunk_size=5), progress=False),
    )


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_a_saved_study_reloads_identical(tmp_path, suffix):
    for ds in (
        basin(3, settings=RunSettings(t_final=5.0, x_max=1.0), progress=False),
        limits(
            [20.0, math.inf],
            [1.0, math.inf],
            shape=2,
            optimal_horizon=None,
            settings=RunSettings(t_final=5.0),
            progress=False,
        ),
        robustness_monte_carlo(3, settings=RunSettings(t_final=5.0), progress=False),
    ):
        path = save(ds, tmp_path / f"{ds.attrs['study']}{suffix}")
        back = load(path)
        xr.testing.assert_identical(back, ds)
        assert back.status.dtype == ds.status.dtype


def test_progress_false_prints_nothing_on_stderr(capfd):
    basin(2, settings=RunSettings(t_final=2.0), progress=False)
    assert capfd.readouterr().err == ""


def test_monte_carlo_reports_the_wilson_interval_of_its_success_rate():
    settings = RunSettings(t_final=20.0)
    ds = basin_monte_carlo(12, seed=5, settings=settings, progress=False)
    k = int(ds.success.sum())
    assert ds.attrs["success_rate"] == k / 12
    assert (ds.attrs["success_ci_low"], ds.attrs["success_ci_high"]) == wilson_interval(k, 12)
    same = basin_monte_carlo(12, seed=5, settings=settings, progress=False)
    xr.testing.assert_identical(ds, same)


def test_wilson_interval_matches_published_values():
    # Newcombe (1998), Stat. Med. 17:857, Table I: 81/263 -> 0.2553-0.3662; 0/10 -> 0-0.2775; 15/148 -> 0.0624-0.1605
    for (k, n), (low, high) in {
        (81, 263): (0.2553, 0.3662),
        (0, 10): (0.0, 0.2775),
        (15, 148): (0.0624, 0.1605),
    }.items():
        got = wilson_interval(k, n)
        assert got == pytest.approx((low, high), abs=6e-5)


@pytest.mark.parametrize(
    ("call", "error", "words"),
    [
        (lambda: basin((3000, 3000)), InputError, "limit"),
        (lambda: basin((0, 3)), InputError, "shape[0] must be at least 1"),
        (lambda: basin_monte_carlo(-5), InputError, "n must be at least 1"),
        (lambda: robustness_monte_carlo(0), InputError, "n must be at least 1"),
        (lambda: basin(3, plane=("theta", "thetadot0")), InputError, "unknown coordinate 'theta'"),
        (lambda: basin(3, plane=("x0", "x0")), InputError, "two different"),
        (lambda: basin(3, ranges={"theta0": (1.0, -1.0)}), InputError, "swapped"),
        (lambda: basin_monte_carlo(3, box={"q0": (0, 1)}), InputError, "box: 'q0' is not swept here"),
        (lambda: basin(3, base_state="hanging"), InputError, "base_state must be 4 finite numbers"),
        (lambda: basin(Params()), InputError, "shape must be an integer"),
        (
            lambda: basin(3, settings={"t_final": 5.0}),
            InputTypeError,
            "settings must be a pendulum.studies.RunSettings",
        ),
        (
            lambda: basin(3, settings=RunSettings(params=Unified())),
            InputTypeError,
            "RunSettings.params must be a pendulum.Params",
        ),
        (
            lambda: basin(3, settings=RunSettings(controller=Params())),
            InputTypeError,
            "RunSettings.controller must be a controller",
        ),
        (
            lambda: RunSettings(u_max=-1.0),
            InputError,
            "RunSettings.u_max must be a positive force in N or inf (no limit), got -1.0",
        ),
        (
            lambda: RunSettings(x_max=0.0),
            InputError,
            "RunSettings.x_max must be a positive track half-length in m or inf (no limit)",
        ),
        (lambda: RunSettings(t_final=0.0), InputError, "RunSettings.t_final must be a positive finite number of s"),
        (lambda: RunSettings(rtol="1e-7"), InputTypeError, "RunSettings.rtol must be a number, got str"),
        (lambda: RunSettings(output_dt=2.0, t_final=1.0), InputError, "RunSettings.output_dt (2 s) must not exceed"),
        (lambda: RunSettings(chunk_size=0), InputError, "RunSettings.chunk_size must be at least 1"),
        (lambda: RunSettings(tolerance=0.05), InputTypeError, "RunSettings.tolerance must be a pendulum.Tolerance"),
        (lambda: RunSettings(method="rk4"), InputError, "RunSettings.method must be None (the package's default)"),
        (lambda: RunSettings().replace(horizon=5.0), InputTypeError, "RunSettings has no field 'horizon'"),
        (lambda: robustness(3, vary=("M", "q")), InputError, "unknown parameter 'q'"),
        (lambda: robustness(3, spread=1.5), InputError, "spread must be a fraction"),
        (lambda: robustness(3, rod_inertia="yes"), InputTypeError, "rod_inertia must be True or False"),
        (lambda: limits([10.0, 10.0]), InputError, "given twice"),
        (lambda: limits(settings=RunSettings(u_max=50.0)), InputError, "settings.u_max: limits sets the force limit"),
        (lambda: limits(settings=RunSettings(x_max=1.0)), InputError, "settings.x_max: limits sets the track"),
        (lambda: smallest_force(settings=RunSettings(u_max=50.0)), InputError, "settings.u_max: smallest_force"),
        (lambda: smallest_force(low=5.0, high=2.0), InputError, "low (5 N) must be below high (2 N)"),
        (lambda: basin(3, executor="local"), InputTypeError, "executor must be a concurrent.futures.Executor"),
        (lambda: wilson_interval(5, 3), InputError, "must not exceed n"),
    ],
)
def test_bad_arguments_give_one_line_input_errors_naming_the_problem(call, error, words):
    with pytest.raises(error) as info:
        call()
    assert words in str(info.value) and "\n" not in str(info.value)


def test_run_settings_are_keyword_only_derived_by_replace_and_default_to_the_packages_method():
    settings = RunSettings(t_final=10.0, u_max=50.0)
    derived = settings.replace(u_max=None, chunk_size=64)
    assert (derived.t_final, derived.u_max, derived.chunk_size) == (10.0, None, 64)
    assert settings.u_max == 50.0  # frozen: replace derives a new one
    assert RunSettings(x_max=math.inf).x_max is None  # inf: no limit, stored as None
    assert RunSettings().method is None  # the package's default method
    with pytest.raises(TypeError):
        RunSettings(10.0)  # keyword-only: a horizon cannot be mistaken for another field


def test_a_study_runs_the_energy_lqr_baseline_as_single_cvodes_runs_do():
    # Any controller: the baseline's basin cells, success for success, against single CVODES runs at 1e-10.
    controller, tol = pendulum.EnergyLQR(), Tolerance()
    ds = basin((3, 3), settings=RunSettings(t_final=10.0, controller=controller), progress=False)
    assert ds.attrs["controller"] == controller.name
    for i in range(3):
        for j in range(3):
            x0 = [0.0, float(ds.theta0[i]), 0.0, float(ds.thetadot0[j])]
            if abs(x0[1]) == math.pi and x0[3] == 0.0:
                continue  # exactly hanging at rest: an equilibrium, which rounding alone decides to leave or not
            run = pendulum.simulate(x0, 10.0, controller=controller, method="cvodes", rtol=1e-10, atol=1e-10)
            x, theta, xdot, thetadot = run.states[-1]
            phi = (theta + math.pi) % (2 * math.pi) - math.pi
            converged = (
                abs(x - controller.x_ref) <= tol.x and abs(phi) <= tol.theta
                and abs(xdot) <= tol.xdot and abs(thetadot) <= tol.thetadot
            )  # fmt: skip
            assert bool(ds.success[i, j]) == converged, (x0, run.states[-1])


def test_the_studies_tolerances_decide_every_verdict_of_the_default_basin_as_1e_10_does():
    # docs/studies.rst: at the studies' rtol = 1e-7, atol = 1e-8 no status of the 41 x 41 basin over 30 s changes
    # against rtol = atol = 1e-10 (the same method, the package's default).
    default = basin((41, 41), progress=False)
    tight = basin((41, 41), settings=RunSettings(rtol=1e-10, atol=1e-10), progress=False)
    assert default.attrs["integrator"] == tight.attrs["integrator"] == pendulum.simulation.default_method().name
    np.testing.assert_array_equal(default["status"].values, tight["status"].values)
