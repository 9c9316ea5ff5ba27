"""Metrics from the integrator's steps and dense output, whatever the output grid (issue 18, item 4).

The reference is :mod:`tests.reference_metrics`: the hand-written model integrated by SciPy's DOP853 at
1e-12, and every metric written again from its definition in continuous time (crossings by brentq on
the dense output, peaks by a bounded search).  Case 1 used to give ``peak_u`` = 5.3 N at 11 output
times, 166 N at 201 and 402 N at 2001; the true peak is 443.05 N at t = 0.967 s.
"""

import functools
import math

import numpy as np
import pytest

import pendulum
from pendulum.paper import paper_case
from tests.reference_metrics import T_FINAL, reference_metrics, solve_reference

GRIDS = (11, 201, 2001)
# How far each metric may be from the reference: crossings in s, lengths in m, velocities, force in N.  The
# run is at rtol = atol = 1e-10 (errors ~1e-7 in the states); a crossing is refined linearly between
# dense samples 1/8 of a step apart (~1e-6 s), a peak on the parabola through three samples (~1e-3 N).
BOUNDS = {
    "swing_up_time": 2e-5,
    "settling_time_x": 5e-5,
    "settling_time_theta": 5e-5,
    "overshoot": 1e-5,
    "peak_deviation": 1e-5,
    "peak_u": 1e-2,
    "peak_x": 1e-5,
    "peak_xdot": 1e-4,
    "peak_thetadot": 1e-4,
    "final_x_error": 1e-6,
    "final_theta_error": 1e-6,
    "final_error": 1e-6,
}
COUNTS = ("oscillations", "swing_reversals", "turns")


@functools.cache  # once per test process
def reference_values(number: int) -> dict[str, float]:
    reference = solve_reference(number, n_points=3001)
    return {name: event.value for name, event in reference_metrics(reference).items()}


@pytest.fixture(params=[1, 2], ids=["case1", "case2"])
def case(request):
    return request.param, reference_values(request.param)


def run_metrics(number: int, n_points: int, **options) -> pendulum.simulation.Metrics:
    c = paper_case(number)
    traj = pendulum.simulate(c.x0, T_FINAL, params=c.params, controller=c.controller, n_points=n_points, **options)
    return traj.metrics()


def test_every_metric_matches_the_continuous_time_reference_at_every_output_grid(case):
    number, expected = case
    per_grid = [run_metrics(number, n, rtol=1e-10, atol=1e-10) for n in GRIDS]
    for n, metrics in zip(GRIDS, per_grid, strict=True):
        assert metrics.basis == "steps"
        for name in COUNTS:
            assert getattr(metrics, name) == expected[name], (n, name)
        for name, bound in BOUNDS.items():
            assert abs(getattr(metrics, name) - expected[name]) <= bound, (n, name, getattr(metrics, name))
    # and the same numbers to the bit: the samples do not depend on the output grid
    assert per_grid[0] == per_grid[1] == per_grid[2]


def test_case_1_peak_force_and_swing_up_at_the_default_tolerances_whatever_the_grid():
    number, expected = 1, reference_values(1)
    assert expected["peak_u"] == pytest.approx(443.05, abs=0.01) and expected["swing_up_time"] == pytest.approx(
        1.24, abs=5e-3
    )
    for n in GRIDS:
        metrics = run_metrics(number, n)  # the default method and tolerances
        assert abs(metrics.peak_u - expected["peak_u"]) < 0.5 and round(metrics.swing_up_time, 2) == 1.24, n
        assert metrics.swing_reversals == expected["swing_reversals"] == 2


def test_a_batch_gives_each_run_the_metrics_of_the_run_alone():
    c = paper_case(1)
    batch = pendulum.simulate_batch([c.x0, [0.0, 0.3, 0.0, 0.0]], 5.0)
    arrays = batch.metrics()
    for i, x0 in enumerate([c.x0, [0.0, 0.3, 0.0, 0.0]]):
        alone = pendulum.simulate(x0, 5.0, n_points=7).metrics()
        assert {k: arrays[k][i] for k in alone.as_dict()} == pytest.approx(alone.as_dict(), nan_ok=True)
        assert batch.metrics_of(i).as_dict() == pytest.approx(alone.as_dict(), nan_ok=True)


@pytest.mark.parametrize("method", ["cvodes", "rk4"])
def test_methods_without_dense_steps_say_their_metrics_are_on_the_output_grid(method):
    metrics = pendulum.simulate([0.01, math.pi, 0, 0], 5.0, method=method, n_points=11).metrics()
    assert metrics.basis == "grid"
    assert not pendulum.simulation.METHODS[method].grid_free_metrics
    with pytest.raises(ValueError, match="no dense output of its steps"):
        pendulum.simulate_batch([0.01, math.pi, 0, 0], 1.0, method=method, n_points=3).metrics(basis="steps")


def test_a_peak_between_samples_is_found_on_the_parabola_and_a_flat_top_is_not_raised():
    from pendulum.simulation._metrics import _refined_peak

    t = np.linspace(0.0, 1.0, 11)
    v = 1.0 - (t - 0.43) ** 2  # the true peak, 1 at t = 0.43, lies between samples
    assert _refined_peak(t, v[None])[0] == pytest.approx(1.0, abs=1e-12)
    flat = np.minimum(v, 0.99)[None]  # a saturated signal: the top is the limit, not above it
    assert _refined_peak(t, flat)[0] == 0.99
