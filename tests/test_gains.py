"""search_gains: what it keeps is admissible by the eigenvalues, what it drops is not, ranking is ordered."""

import numpy as np
import pytest

import pendulum
from pendulum import Params, Unified
from pendulum.stability._gains import search_gains


def max_real(which, gains):
    return pendulum.eigenvalues(which, params=Params(), gains=gains).real.max(axis=1)


def test_kept_gains_are_admissible_by_the_eigenvalues_and_lie_in_the_box():
    found = search_gains(
        {"k1": (0, 20), "k2": (0, 300), "k3": (0, 20), "k4": (0, 150)}, n=3000, seed=7, params=Params()
    )
    assert 0 < len(found) < 3000
    assert np.all(max_real("up", found.gains) < 0) and np.all(max_real("down", found.gains) > 0)
    assert np.all((found.gains[:, 1] >= 0) & (found.gains[:, 1] <= 300))
    np.testing.assert_array_equal(found.gains[:, 4:], np.tile([3.0, 0.0], (len(found), 1)))  # fixed at base


def test_the_kept_fraction_is_the_fraction_of_admissible_samples_by_eigenvalues():
    found = search_gains(n=4000, seed=3, params=Params())
    rng = np.random.default_rng(3)  # the same draws, order k1..k4 as in DEFAULT_RANGES
    gains = np.tile(Unified().vector(), (4000, 1))
    for column, (low, high) in enumerate([(0, 20), (0, 300), (0, 20), (0, 150)]):
        gains[:, column] = rng.uniform(low, high, 4000)
    expected = (max_real("up", gains) < 0) & (max_real("down", gains) > 0)
    assert len(found) == expected.sum()
    np.testing.assert_array_equal(found.gains, gains[expected])


def test_same_seed_same_result_and_fixed_gains_come_from_base():
    a = search_gains({"k2": (0, 300)}, n=500, seed=11, controller=Unified(k1=1, c=0.5), params=Params())
    b = search_gains({"k2": (0, 300)}, n=500, seed=11, controller=Unified(k1=1, c=0.5), params=Params())
    np.testing.assert_array_equal(a.gains, b.gains)
    assert np.all(a.gains[:, [0, 2, 3, 4]] == [1, 6, 60, 0.5])
    ((lo, _),) = pendulum.admissible_intervals("k2", params=Params(), controller=Unified(k1=1))
    assert np.all(a.gains[:, 1] > lo)  # only k2 varies: exactly the values above the Delta3 bound


def test_decay_rate_ranking_is_best_first_and_matches_the_eigenvalues():
    found = search_gains(n=1000, seed=2, rank_by="decay_rate", params=Params())
    assert np.all(np.diff(found.decay_rate) <= 0)
    np.testing.assert_allclose(found.decay_rate, -max_real("up", found.gains), rtol=1e-9)


def test_simulated_ranking_puts_converged_runs_first_in_increasing_order():
    found = search_gains(n=60, seed=5, rank_by="settling_time", t_final=10.0, params=Params())
    finite = np.isfinite(found.score)
    assert finite.any()
    assert finite[: finite.sum()].all()  # runs that did not converge (score inf) come last
    assert np.all(np.diff(found.score[finite]) >= 0)
    best = pendulum.simulate_batch([0.01, np.pi, 0, 0], 10.0, gains=found.gains[:1], n_points=1001)
    assert best.converged[0]


def test_an_empty_box_region_returns_no_gains():
    found = search_gains({"k1": (-5, -1)}, n=200, seed=0, params=Params())  # k1 < 0: a4 < 0 upright
    assert len(found) == 0 and found.fraction == 0.0 and found.controllers() == []


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ranges": {"k9": (0, 1)}}, "unknown gain"),
        ({"ranges": {"k1": (2, 1)}}, "low <= high"),
        ({"ranges": {"k1": 3}}, "pair"),
        ({"n": 0}, "n must be an integer from 1 to"),
        ({"rank_by": "beauty"}, "rank_by must be one of"),
    ],
)
def test_bad_search_arguments_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        search_gains(**kwargs, params=Params())


def _clipped_scipy_run(gains, u_max, t_final):
    """The test's own saturated closed loop (tests/reference_model.py, the force clipped), DOP853 at 1e-10."""
    from scipy.integrate import solve_ivp

    from tests import reference_model

    rhs = reference_model.scalar_closed_loop(Params().vector(), gains, u_max=u_max)
    t = np.linspace(0.0, t_final, round(t_final / 0.01) + 1)
    return t, solve_ivp(rhs, (0.0, t_final), [0.01, np.pi, 0, 0], "DOP853", t_eval=t, rtol=1e-10, atol=1e-10).y.T


def test_a_search_under_a_force_limit_agrees_with_an_independent_saturated_integration():
    found = search_gains(n=60, seed=5, rank_by="swing_up_time", u_max=40.0, t_final=10.0, params=Params())
    assert found.u_max == 40.0 and found.swings_up is not None
    assert 0 < found.swings_up.sum() < len(found)  # 40 N separates gains that swing up from gains that do not
    checked = 0
    for i in [*range(3), *range(len(found) - 3, len(found))]:  # the three best and the three worst
        t, states = _clipped_scipy_run(found.gains[i], 40.0, 10.0)
        phi = np.mod(states[:, 1] + np.pi, 2 * np.pi) - np.pi
        final = np.abs([states[-1, 0] - found.gains[i, 5], phi[-1], states[-1, 2], states[-1, 3]])
        converged = bool(np.all(final <= [0.5, 0.05, 0.5, 0.5]))
        if np.any(np.abs(final - [0.5, 0.05, 0.5, 0.5]) < 0.02 * np.array([0.5, 0.05, 0.5, 0.5])):
            continue  # too near the classification threshold to compare
        assert converged == bool(found.swings_up[i]), i
        if converged:
            outside = np.flatnonzero(np.abs(phi) >= np.pi / 2)
            swing = t[outside[-1] + 1] if outside.size else 0.0
            assert abs(found.score[i] - swing) <= 0.011, (i, found.score[i], swing)
        checked += 1
    assert checked >= 4


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"u_max": 50.0}, "u_max only act"),
        ({"u_max": 50.0, "rank_by": "decay_rate"}, "u_max only act"),
        (
            {"u_max": 0.0, "rank_by": "peak_force"},
            r"search_gains\.u_max must be a positive finite force in N, got 0\.0",
        ),
        (
            {"u_max": float("inf"), "rank_by": "peak_force"},
            r"search_gains\.u_max must be a positive finite force in N, got inf",
        ),
        (
            {"u_max": "50", "rank_by": "peak_force"},
            r"search_gains\.u_max must be a positive finite force in N, got '50'",
        ),
        (
            {"x_max": -1.0, "rank_by": "peak_force"},
            r"search_gains\.x_max must be a positive track half-length in m or inf",
        ),
    ],
)
def test_bad_limits_of_a_search_raise_value_error_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        search_gains(n=10, **kwargs, params=Params())
