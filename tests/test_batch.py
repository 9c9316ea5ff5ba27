"""pendulum.simulate_batch: accuracy against simulate, compiled code and its cache, fallback, statuses, sweeps."""

import math
import subprocess
import sys

import numpy as np
import pytest

import pendulum
from pendulum.model import closed_loop_of
from pendulum.simulation import _cache as cache
from pendulum.simulation import _compiled as compiled
from pendulum.simulation._methods import rk4 as rk4_module
from pendulum.simulation._status import statuses


def random_states(rng, n):
    return np.column_stack(
        [rng.uniform(-0.5, 0.5, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-1.0, 1.0, n)]
    )


@pytest.mark.slow
def test_batch_at_dt_1e3_agrees_with_simulate_on_100_random_states_within_the_rk4_error_estimate(rng):
    # The bound: RK4 is fourth order, so its global error at step h is
    # e(h) ~ C h^4 and X_h - X_{h/2} = (15/16) e(h) + O(h^5) (Richardson).  We assert, per run and
    # over every state and output time, |batch(h) - CVODES| <= 1.5 * (16/15) |batch(h) - batch(h/2)|
    # + 1e-8 (the CVODES reference at 1e-12 is good to ~1e-9 here); and, as a plain number,
    # at most 1e-3 relative to the run's largest |state| (RK4 at 1e-3 on this fast swing-up).
    x0 = random_states(rng, 100)
    coarse = pendulum.simulate_batch(x0, 10.0, method="rk4", dt=1e-3, n_points=101)
    fine = pendulum.simulate_batch(x0, 10.0, method="rk4", dt=5e-4, n_points=101)
    estimate = np.abs(coarse.states - fine.states).max(axis=(1, 2)) * 16 / 15
    compared = 0
    for i in range(len(x0)):  # the reference, one run at a time, is the test's loop (not the library's)
        if coarse.status[i] in ("non-finite", "diverged"):  # ran away: so does the reference
            assert pendulum.simulate(x0[i], 10.0, rtol=1e-12, atol=1e-12, n_points=101).status == "diverged"
            continue
        reference = pendulum.simulate(x0[i], 10.0, rtol=1e-12, atol=1e-12, n_points=101).states
        error = np.abs(coarse.states[i] - reference).max()
        assert error <= 1.5 * estimate[i] + 1e-8, (i, error, estimate[i])
        assert error <= 1e-3 * np.abs(reference).max(), (i, error)
        compared += 1
    assert compared >= 95


def test_compiled_batch_reproduces_the_casadi_graph_of_simulate_rk4(rng):
    x0 = random_states(rng, 5)
    batch = pendulum.simulate_batch(x0, 2.0, method="rk4", dt=1e-3, n_points=21)
    for i in range(5):
        single = pendulum.simulate(x0[i], 2.0, method="rk4", dt=1e-3, n_points=21)
        np.testing.assert_allclose(batch.states[i], single.states, rtol=0, atol=1e-12)
    assert batch.method == "rk4"


def test_first_call_compiles_into_the_cache_dir_and_later_calls_reuse_the_library(tmp_path, monkeypatch):
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(tmp_path))
    result = pendulum.simulate_batch([0.01, math.pi, 0, 0], 0.7, method="rk4", dt=1e-3, n_points=8)
    libraries = list(tmp_path.glob("pendulum_rk4_*_100x7_*.so"))
    assert len(libraries) == 1 and result.method == "rk4"
    stamp = libraries[0].stat().st_mtime_ns

    def must_not_compile(*args):
        raise AssertionError("recompiled although the library is cached")

    monkeypatch.setattr(cache, "_build", must_not_compile)
    cache._load.cache_clear()  # a fresh process: only the disk cache is left
    again = pendulum.simulate_batch([0.01, math.pi, 0, 0], 0.7, method="rk4", dt=1e-3, n_points=8)
    np.testing.assert_array_equal(again.states, result.states)
    assert libraries[0].stat().st_mtime_ns == stamp


def test_the_generated_source_and_its_cache_entry_change_with_the_configuration():
    loop = closed_loop_of(pendulum.Unified())
    (name_a, source_a), (name_b, source_b) = compiled.rk4_source(loop, 50, 3), compiled.rk4_source(loop, 51, 3)
    assert source_a != source_b and name_a != name_b
    paths = {
        cache.library_path(name_a, source_a, "gcc"),
        cache.library_path(name_b, source_b, "gcc"),
        cache.library_path(name_a, source_a, "/usr/bin/cc"),
    }
    assert len(paths) == 3


def test_a_compiler_that_fails_makes_the_batch_warn_once_and_use_numpy(tmp_path, monkeypatch, rng):
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(tmp_path))
    x0 = random_states(rng, 3)
    expected = pendulum.simulate_batch(x0, 0.5, n_points=6, method="rk4-numpy")
    monkeypatch.setattr(rk4_module, "find_compiler", lambda: "/bin/false")
    with pytest.warns(RuntimeWarning, match="uses the slower numpy RK4") as record:
        result = pendulum.simulate_batch(x0, 0.5, n_points=6, method="rk4")
    assert len(record) == 1 and result.method == "rk4"
    np.testing.assert_array_equal(result.states, expected.states)
    assert not list(tmp_path.glob("*.so"))


def test_without_a_compiler_the_batch_warns_once_and_falls_back_to_numpy(monkeypatch, rng):
    x0 = random_states(rng, 4)
    expected = pendulum.simulate_batch(x0, 1.0, n_points=11, method="rk4")
    monkeypatch.setattr(rk4_module, "find_compiler", lambda: None)
    with pytest.warns(RuntimeWarning, match="no C compiler") as record:
        fallback = pendulum.simulate_batch(x0, 1.0, n_points=11, method="rk4")
    assert len(record) == 1 and "\n" not in str(record[0].message)
    assert fallback.method == "rk4"
    np.testing.assert_allclose(fallback.states, expected.states, rtol=0, atol=1e-10)


def test_divergent_runs_are_marked_per_run_and_do_not_spoil_the_others():
    # theta0 = -2.414 lies in one of the narrow bands where the cart runs away (found by a sweep)
    x0 = np.array([[0.01, math.pi, 0, 0], [0.01, -2.414, 0, 0], [0.0, 0.3, 0, 0]])
    result = pendulum.simulate_batch(x0, 10.0)
    assert result.status.tolist() == ["converged", "diverged", "converged"]
    # the adaptive default stops the runaway at the bound: its final state is there, finite
    assert np.isfinite(result.final).all() and max(abs(result.final[1, 0]), abs(result.final[1, 2])) > 100
    assert result.info["t_reached"][1] < 10.0 and result.message(1).startswith("diverged: ")
    alone = pendulum.simulate_batch(x0[[0, 2]], 10.0)
    np.testing.assert_array_equal(alone.final, result.final[[0, 2]])
    assert result.counts() == {
        "converged": 2,
        "unsettled": 0,
        "diverged": 1,
        "non-finite": 0,
        "off-track": 0,
        "failed": 0,
        "inaccurate": 0,
    }
    rk4 = pendulum.simulate_batch(x0, 10.0, method="rk4")  # RK4 runs on: its state overflows
    assert rk4.status.tolist() == ["converged", "non-finite", "converged"]


def test_status_follows_the_documented_tolerances():
    final = np.array(
        [
            [0.1, 2 * np.pi + 0.01, 0.0, 0.0],  # upright after a turn: converged
            [0.9, 0.0, 0.0, 0.0],  # 0.9 m from x_ref: unsettled
            [150.0, 1.0, 3.0, 0.0],  # ran away
            [np.nan, 0, 0, 0],
        ]
    )
    status = statuses(np.full(4, "ok"), final, np.zeros(4), pendulum.Tolerance())
    assert status.tolist() == ["converged", "unsettled", "diverged", "non-finite"]


def test_swing_up_sweep_over_10000_initial_angles_flags_between_a_fifth_of_a_percent_and_three_percent():
    # What this pins: at dt = 2e-3, between 0.2 % and 3 % of hanging starts run away (non-finite or
    # diverged) and over 30 % converge.  The exact fraction (1.48 % at dt = 1e-3) is the code's output,
    # not pinned; the runaway of one of them is checked against SciPy in test_paper_cases.py.
    x0 = np.zeros((10_000, 4))
    x0[:, 0], x0[:, 1] = 0.01, np.linspace(-np.pi, np.pi, 10_000)
    result = pendulum.simulate_batch(x0, 10.0, method="rk4", dt=2e-3)
    counts = result.counts()
    bad = counts["non-finite"] + counts["diverged"]
    assert 0.002 < bad / 10_000 < 0.03, counts
    assert counts["converged"] > 3000


def test_per_run_gains_and_plants_match_separate_single_runs():
    gains = np.array([[2.0, 140.0, 6.0, 60.0, 3.0, 0.0], [3.0, 120.0, 5.0, 50.0, 2.0, 1.0]])
    plants = np.array([[1.0, 1.0, 0.3, 9.81, 1e-4, 0.03], [2.0, 0.5, 0.4, 9.81, 0.0, 0.02]])
    batch = pendulum.simulate_batch([0.0, 0.4, 0.0, 0.0], 3.0, gains=gains, plants=plants, n_points=31, method="rk4")
    for i in range(2):
        single = pendulum.simulate(
            [0.0, 0.4, 0.0, 0.0],
            3.0,
            method="rk4",
            n_points=31,
            controller=pendulum.Unified(*gains[i]),
            params=pendulum.Params(*plants[i]),
        )
        np.testing.assert_allclose(batch.states[i], single.states, rtol=0, atol=1e-12)


def test_four_column_gains_take_c_and_x_ref_from_the_controller():
    batch = pendulum.simulate_batch(
        [0.0, 0.4, 0.0, 0.0],
        1.0,
        gains=[[2, 140, 6, 60], [2, 100, 6, 60]],
        controller=pendulum.Unified(c=1.0, x_ref=2.0),
        method="rk4",
    )
    np.testing.assert_array_equal(batch.gains[:, 4:], [[1.0, 2.0], [1.0, 2.0]])
    single = pendulum.simulate(
        [0.0, 0.4, 0.0, 0.0], 1.0, method="rk4", n_points=2, controller=pendulum.Unified(2, 100, 6, 60, 1.0, 2.0)
    )
    np.testing.assert_allclose(batch.final[1], single.states[-1], rtol=0, atol=1e-12)


def test_batch_force_along_trajectories_is_law_9_written_here(rng):
    batch = pendulum.simulate_batch(random_states(rng, 3), 5.0, n_points=251, method="rk4")
    x, th, xd, thd = batch.states[1].T
    np.testing.assert_allclose(batch.u[1], 2 * x + 140 * np.sin(th) + (6 - 3 * thd**2) * xd + 60 * thd, atol=1e-9)


def test_grid_metrics_without_saved_trajectories_say_how_to_get_them():
    with pytest.raises(ValueError, match="n_points"):
        pendulum.simulate_batch([0.0, 0.3, 0, 0], 1.0, method="rk4").metrics()


def test_adaptive_batch_metrics_come_from_the_steps_and_need_no_saved_trajectories():
    x0 = [[0.01, math.pi, 0, 0], [0.0, 0.3, 0, 0]]
    batch = pendulum.simulate_batch(x0, 5.0)
    metrics = batch.metrics()
    for i in range(2):  # each run's metrics are those of the same run alone
        single = pendulum.simulate(x0[i], 5.0, n_points=3).metrics()
        assert single.basis == "steps"
        assert metrics["peak_u"][i] == single.peak_u and metrics["swing_up_time"][i] == single.swing_up_time


def test_the_thread_map_is_built_once_per_batch_size():
    rk4_module._mapped.cache_clear()
    for _ in range(3):
        pendulum.simulate_batch(np.zeros((7, 4)), 0.5, method="rk4")
    assert rk4_module._mapped.cache_info().misses == 1


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((np.zeros((3, 3)), 1.0), {}, r"x0 must have shape \(4,\) or \(B, 4\)"),
        ((np.zeros((0, 4)), 1.0), {}, r"x0 must have shape"),
        (([0, np.nan, 0, 0], 1.0), {}, "x0 contains NaN"),
        ((np.zeros(4), 0.0), {}, "t_final must be positive"),
        ((np.zeros(4), 1.0), dict(dt=0.0, method="rk4"), "dt must be positive"),
        (
            (np.zeros(4), 1.0),
            dict(dt=1e-3),
            "dt applies to fixed-step method='rk4' only; method='auto' would ignore it",
        ),
        ((np.zeros(4), 1.0), dict(method="compiled"), "method='compiled' is now called 'rk4'"),
        ((np.zeros(4), 1.0), dict(n_points=1), "n_points must be an integer >= 2"),
        ((np.zeros(4), 1.0), dict(method="gpu"), "unknown method 'gpu'"),
        ((np.zeros(4), 1.0), dict(threads=0), "threads must be a positive integer"),
        ((np.zeros((3, 4)), 1.0), dict(gains=np.ones((2, 6))), "batch sizes differ"),
        ((np.zeros(4), 1.0), dict(gains=np.ones((2, 7))), r"gains must have shape \(j,\) or \(B, j\) with 1 <= j <= 6"),
        (
            (np.zeros(4), 1.0),
            dict(plants=[1, 1, 0.3, 9.81, 0, 0.03], params=pendulum.Params(M=2.0)),
            "either as params= .* or as plants=",
        ),
        (
            (np.zeros(4), 1.0),
            dict(plants=[[1, 1, 0.3, 9.81, 0, 0], [1, -1, 0.3, 9.81, 0, 0]]),
            r"plants\[1\] m must be positive",
        ),
        ((np.zeros(4), 1.0), dict(plants=[[1, 1, 0.3, 9.81, -1, 0]]), r"plants\[0\] beta must be non-negative"),
    ],
)
def test_bad_batch_input_raises_value_error_naming_the_problem(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        pendulum.simulate_batch(*args, **kwargs)


def test_serial_and_threaded_maps_give_identical_runs(rng):
    x0 = random_states(rng, 6)
    for method in ("rk4", "auto"):
        serial = pendulum.simulate_batch(x0, 1.0, threads=1, n_points=11, method=method)
        threaded = pendulum.simulate_batch(x0, 1.0, threads=3, n_points=11, method=method)
        np.testing.assert_array_equal(serial.states, threaded.states)


def test_long_trajectories_are_mapped_in_chunks_with_the_same_result(monkeypatch, rng):
    x0 = random_states(rng, 7)
    whole = pendulum.simulate_batch(x0, 1.0, n_points=21, method="rk4")
    monkeypatch.setattr(rk4_module, "_MAX_OUTPUTS_PER_CALL", 45)  # 2 runs of 20 outputs per call
    chunked = pendulum.simulate_batch(x0, 1.0, n_points=21, method="rk4")
    np.testing.assert_array_equal(chunked.states, whole.states)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="taskset pins a process to CPUs on Linux only")
def test_thread_count_defaults_to_the_cpus_this_process_may_use():
    # Pinned to one CPU by the operating system (taskset), the default is one thread.
    code = "from pendulum.simulation import available_threads; print(available_threads())"
    out = subprocess.run(["taskset", "-c", "0", sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "1"
