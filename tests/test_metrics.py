"""The metrics of pendulum.simulation on hand-made signals whose metrics are known in closed form."""

import math

import numpy as np
import pytest

from pendulum.simulation import METRIC_NAMES, Metrics, compute_metrics, energy_used, metric_arrays


def run(t, x=None, theta=None, xdot=None, thetadot=None, u=None, x_ref=0.0, **options):
    zero = np.zeros_like(t)
    states = np.column_stack([zero if v is None else v for v in (x, theta, xdot, thetadot)])
    return compute_metrics(t, states, zero if u is None else u, x_ref=x_ref, **options)


def test_swing_up_time_is_the_first_time_after_which_the_angle_stays_in_the_upper_half_plane():
    t = np.linspace(0.0, 10.0, 10_001)
    theta = np.pi * np.exp(-t / 2)  # |theta| < pi/2 from t = 2 ln 2 on
    assert run(t, theta=theta).swing_up_time == pytest.approx(2 * math.log(2), abs=1e-3)


def test_swing_up_time_uses_the_wrapped_angle_so_full_turns_do_not_matter():
    t = np.linspace(0.0, 1.0, 101)
    theta = 2 * np.pi + np.where(t < 0.5, 3.0, 0.1)  # 3 rad past a full turn, then 0.1 rad
    metrics = run(t, theta=theta)
    assert metrics.swing_up_time == pytest.approx(0.5)
    assert metrics.turns == 1


def test_no_swing_up_gives_nan_and_undefined_counts():
    t = np.linspace(0.0, 1.0, 11)
    metrics = run(t, theta=np.full_like(t, np.pi))
    assert math.isnan(metrics.swing_up_time) and math.isnan(metrics.overshoot)
    assert metrics.oscillations == -1


def test_oscillations_count_swings_through_upright_larger_than_the_threshold():
    t = np.linspace(0.0, 10.0, 100_001)
    theta = 0.5 * np.exp(-0.5 * t) * np.cos(np.pi * t)  # crosses 0 at t = 0.5, 1.5, ...
    # swing after the k-th crossing peaks near 0.5 exp(-0.5 k): above 1 degree for k = 1..6
    peaks = 0.5 * np.exp(-0.5 * np.arange(1, 10))
    assert run(t, theta=theta).oscillations == np.count_nonzero(peaks >= math.radians(1))
    assert run(t, theta=theta, threshold=0.1).oscillations == np.count_nonzero(peaks >= 0.1)


def test_swing_reversals_count_the_sign_changes_of_thetadot_before_swing_up():
    t = np.linspace(0.0, 3.0, 3001)
    theta = np.where(t < 2.0, np.pi, 0.0)
    thetadot = np.sin(2 * np.pi * t + 0.1)  # sign changes at 6 times in (0, 3); 4 of them before t = 2
    assert run(t, theta=theta, thetadot=thetadot).swing_reversals == 4


def test_overshoot_is_the_excursion_past_x_ref_in_the_direction_of_approach():
    t = np.linspace(0.0, 10.0, 1001)
    x = 3.0 - 3.0 * np.exp(-t) * np.cos(t)  # approaches 3 from below; x - 3 peaks where tan t = -1
    metrics = run(t, x=x, x_ref=3.0)
    assert metrics.overshoot == pytest.approx(3.0 * math.exp(-3 * math.pi / 4) * math.sqrt(0.5), rel=1e-4)
    assert metrics.peak_deviation == pytest.approx(3.0)
    assert metrics.final_x_error == pytest.approx(x[-1] - 3.0)


def test_settling_time_is_where_the_error_enters_the_2_percent_band_for_good():
    t = np.linspace(0.0, 10.0, 100_001)
    metrics = run(t, x=np.exp(-t), theta=0.5 * np.exp(-2 * t))
    assert metrics.settling_time_x == pytest.approx(math.log(50), abs=1e-4)
    assert metrics.settling_time_theta == pytest.approx(math.log(50) / 2, abs=1e-4)


def test_settling_time_is_nan_when_the_band_is_not_reached_within_the_horizon():
    t = np.linspace(0.0, 1.0, 11)
    assert math.isnan(run(t, x=1 + t).settling_time_x)


def test_peaks_and_final_error():
    t = np.linspace(0.0, 1.0, 5)
    metrics = run(
        t,
        x=np.array([0.0, -2.0, 1.0, 0.5, 0.2]),
        xdot=np.array([0, 3.0, -4.0, 0, 0.1]),
        thetadot=np.array([0, 0, -7.0, 1, 0.0]),
        u=np.array([0, -300.0, 200, 0, 0]),
    )
    assert (metrics.peak_x, metrics.peak_xdot, metrics.peak_thetadot, metrics.peak_u) == (2.0, 4.0, 7.0, 300.0)
    assert metrics.final_error == pytest.approx(0.2)


def test_each_row_of_a_batch_gets_the_metrics_of_its_own_closed_form_signal_and_x_ref():
    # Two runs in one call, with different signals and commands, and metrics known by hand: so the rows
    # are neither mixed nor given each other's x_ref.  Crossing times on a grid of spacing dt are the
    # first output time after the crossing: in (t, t + dt].
    t = np.linspace(0.0, 5.0, 5001)
    dt = t[1] - t[0]
    states = np.zeros((2, t.size, 4))
    states[0, :, 1] = np.pi * np.exp(-t)  # |phi| < pi/2 from ln 2 on, within 2 % of pi from ln 50; x = 0 = x_ref
    states[1, :, 0] = 1 + np.exp(-t)  # upright throughout; e_x = exp(-t) for x_ref = 1: within 2 % from ln 50
    arrays = metric_arrays(t, states, np.zeros((2, t.size)), [0.0, 1.0])
    assert tuple(arrays) == METRIC_NAMES
    assert math.log(2) < arrays["swing_up_time"][0] <= math.log(2) + dt and arrays["swing_up_time"][1] == 0.0
    assert math.log(50) < arrays["settling_time_theta"][0] <= math.log(50) + dt
    assert math.log(50) < arrays["settling_time_x"][1] <= math.log(50) + dt
    assert arrays["settling_time_x"][0] == 0.0 and arrays["settling_time_theta"][1] == 0.0
    assert arrays["peak_x"].tolist() == [0.0, 2.0]
    assert arrays["peak_deviation"].tolist() == [0.0, 1.0]
    assert arrays["overshoot"].tolist() == [0.0, 0.0]  # row 1 approaches x_ref from above and never passes it
    # to rounding: (1 + e^-5) - 1, and the wrap (theta + pi) mod 2 pi - pi, are not exact in floating point
    np.testing.assert_allclose(arrays["final_x_error"], [0.0, math.exp(-5.0)], rtol=0, atol=1e-14)
    np.testing.assert_allclose(arrays["final_theta_error"], [np.pi * math.exp(-5.0), 0.0], rtol=0, atol=1e-14)


def test_metrics_is_frozen_and_validates_shapes():
    t = np.linspace(0.0, 1.0, 3)
    metrics = run(t)
    assert isinstance(metrics, Metrics)
    with pytest.raises(AttributeError):
        metrics.peak_u = 1.0
    with pytest.raises(ValueError, match=r"states \(N, 4\)"):
        compute_metrics(t, np.zeros((3, 3)), np.zeros(3))


def test_energy_used_is_the_integral_of_the_absolute_power_for_one_run_and_a_batch():
    # u = cos(t) on a cart moving at 1 m/s for 2 pi s: the work in either direction is the integral of |cos|, 4 J.
    t = np.linspace(0.0, 2 * np.pi, 100_001)
    states = np.zeros((t.size, 4))
    states[:, 2] = 1.0
    assert energy_used(t, states, np.cos(t)) == pytest.approx(4.0, rel=1e-8)
    batch = energy_used(t, np.stack([states, 2 * states]), np.stack([np.cos(t), np.ones_like(t)]))
    np.testing.assert_allclose(batch, [4.0, 4 * np.pi], rtol=1e-8)
    with pytest.raises(ValueError, match="expected t"):
        energy_used(t[:3], states, np.cos(t))
