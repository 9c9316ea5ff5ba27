"""A control law that returns NaN or +-inf is reported non-finite, with or without a force limit (issue 17, item 3).

A force limit used to hide it: ``fmin(fmax(u, -u_max), u_max)`` turns NaN into -u_max, and clipping
turns +inf into +u_max, so a failed law ran as a bang-bang law with status "ok".
"""

import math

import casadi as ca
import numpy as np
import pytest

import pendulum
from pendulum.model import closed_loop_of
from pendulum.simulation import METHODS

X0 = [0.0, 0.1, 0.0, 0.0]


def constant_law(value: float) -> pendulum.CasadiController:
    """u = value whatever the state (value NaN or inf): a law that has failed."""
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    name = "nan_law" if math.isnan(value) else "inf_law"
    u = value + 0 * gains[0] + 0 * state[0]
    return pendulum.CasadiController(ca.Function(name, [state, gains, params], [u]), [1.0])


LAWS = [math.nan, math.inf]


@pytest.mark.parametrize("u_max", [None, 10.0])
@pytest.mark.parametrize("value", LAWS, ids=["nan", "inf"])
@pytest.mark.parametrize("method", METHODS)
def test_a_non_finite_force_ends_a_single_run_non_finite_whatever_the_limit(method, value, u_max):
    traj = pendulum.simulate(X0, 1.0, controller=constant_law(value), method=method, u_max=u_max, n_points=11)
    assert traj.status == "non-finite" and not traj.success, traj.message
    assert traj.info["t_reached"] == 0.0 and traj.t.tolist() == [0.0], traj.t
    assert traj.message.startswith("non-finite: ") and "t = 0 s" in traj.message


@pytest.mark.parametrize("u_max", [None, 10.0])
@pytest.mark.parametrize("value", LAWS, ids=["nan", "inf"])
@pytest.mark.parametrize("method", METHODS)
def test_a_non_finite_force_makes_every_batch_run_non_finite_whatever_the_limit(method, value, u_max):
    result = pendulum.simulate_batch(
        [X0, [0.0, -0.2, 0.0, 0.0]], 1.0, controller=constant_law(value), method=method, u_max=u_max, n_points=11
    )
    assert result.status.tolist() == ["non-finite", "non-finite"]
    # every method stops each run where it became non-finite: at t = 0, its final state the initial one
    assert result.info["t_reached"].tolist() == [0.0, 0.0]
    np.testing.assert_array_equal(result.final, [X0, [0.0, -0.2, 0.0, 0.0]])
    u = result.u[:, 0]  # the force at t = 0, from the finite initial states: the law's value, not a bound
    assert (np.isnan(u) if math.isnan(value) else u == value).all(), u


def test_a_limit_still_clips_a_finite_force_and_keeps_nan_where_the_law_fails():
    # u = 1000 (state[0] < 1) or NaN (state[0] >= 1): a law that fails only in part of the state space
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 1), ca.SX.sym("params", 6)
    law = ca.Function("partly_nan", [state, gains, params], [ca.if_else(state[0] < 1, 1000 * gains[0], math.nan)])
    loop = closed_loop_of(pendulum.CasadiController(law, [1.0]), u_max=10.0)
    plant = pendulum.Params().vector()
    assert float(loop.force([0.0, 0.0, 0.0, 0.0], [1.0], plant)) == 10.0
    assert math.isnan(float(loop.force([2.0, 0.0, 0.0, 0.0], [1.0], plant)))
    assert not np.isfinite(np.asarray(loop.rhs([2.0, 0.0, 0.0, 0.0], [1.0], plant))[2:]).any()  # accelerations


def test_the_numpy_closed_loop_passes_a_non_finite_force_through_the_limit():
    loop = closed_loop_of(pendulum.Unified(), u_max=10.0)
    gains, plant = list(pendulum.Unified().vector()), list(pendulum.Params().vector())
    inf_state = np.array([[np.inf], [0.0], [0.0], [0.0]])  # law (9): u = -k1 x = -inf, which clip made -10
    rows = loop.numpy_rhs(inf_state, gains, plant)
    assert not np.isfinite(np.concatenate([np.ravel(r) for r in rows[2:]])).all()
    finite = loop.numpy_rhs(np.array([[0.01], [math.pi], [0.0], [0.0]]), gains, plant)
    assert np.isfinite(np.concatenate([np.ravel(r) for r in finite])).all()
