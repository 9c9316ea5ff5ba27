"""Sampled-data runs (issue 20, item 3): ``simulate(..., sample_time=dt)`` samples the controller every dt and holds
its input (zero-order hold).  Pinned against a SciPy DOP853 replay of the same hold on the hand-written model of
tests/reference_model.py and the independent Furuta model of tests/reference_plants.py, and against the
continuous run as the sample time shrinks (first order, as a hold is)."""

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pendulum
from pendulum.errors import InputError
from tests import reference_model as model
from tests import reference_plants as ref


def _scipy_hold(rhs, law, x0, t_final, sample_time, t_eval, u_max=None):
    """The zero-order hold replayed with SciPy: u = law(t_k, x(t_k)), held over [t_k, t_k+1)."""
    out = np.full((t_eval.size, len(x0)), np.nan)
    state = np.array(x0, dtype=float)
    n = math.floor(t_final / sample_time * (1 + 1e-12))
    bounds = [k * sample_time for k in range(n + 1)] + ([t_final] if n * sample_time < t_final - 1e-12 else [])
    out[0] = state
    for a, b in itertools.pairwise(bounds):
        u = law(a, state)
        if u_max is not None:
            u = min(max(u, -u_max), u_max)
        done = solve_ivp(lambda _t, x, u=u: rhs(x, u), (a, b), state, method="DOP853", rtol=1e-12, atol=1e-12,
                         dense_output=True)  # fmt: skip
        inside = (t_eval > a + 1e-12) & (t_eval <= b + 1e-12)
        if inside.any():
            out[inside] = done.sol(t_eval[inside]).T
        state = done.y[:, -1]
    return out


def test_law_9_held_every_5_ms_is_scipys_hold_on_the_reference_model():
    params, gains = pendulum.Params(), pendulum.Unified()
    t = np.linspace(0.0, 3.0, 301)
    x0 = [0.01, math.pi, 0.0, 0.0]

    def rhs(x, u):
        return model.open_loop(x, u, params.vector())

    def law(_t, x):
        return float(model.unified_force(x, gains.vector()))

    for u_max in (None, 200.0):
        reference = _scipy_hold(rhs, law, x0, 3.0, 0.005, t, u_max=u_max)
        run = pendulum.simulate(x0, 3.0, sample_time=0.005, u_max=u_max, n_points=301, rtol=1e-11, atol=1e-11)
        assert run.method == "cvodes" and run.info["samples"] == 601
        assert run.status in ("converged", "unsettled"), run.message  # 3 s: a swing-up under way, no failure
        np.testing.assert_allclose(run.states, reference, rtol=0, atol=2e-6, err_msg=f"u_max={u_max}")
        held = np.array([law(0, s) for s in run.states[::1]])  # at output times that are sample times, u is the law's
        on_samples = np.isclose(np.mod(run.t + 1e-12, 0.005), 0, atol=1e-9)
        expected = held if u_max is None else np.clip(held, -u_max, u_max)
        np.testing.assert_allclose(run.u[on_samples], expected[on_samples], rtol=1e-7, atol=1e-7)
        if u_max is not None:
            assert np.abs(run.u).max() <= u_max


def test_a_time_varying_controller_is_asked_through_sample_and_another_plant_is_held_too():
    furuta = pendulum.plant("furuta")
    lqr = pendulum.LQR(params=furuta.Params(), Q=[1, 10, 1, 1], R=50.0)
    values = {p.name: p.default for p in furuta.parameters}

    class Delayed(pendulum.LQR):
        """The LQR, switched on at t = 0.02 s: a controller that needs the time."""

        def sample(self, t, state):
            return 0.0 if t < 0.02 else self.force(state)

    delayed = Delayed(params=furuta.Params(), Q=[1, 10, 1, 1], R=50.0)
    # This LQR's loop is fast (a closed-loop eigenvalue near -1.98e3 1/s on the QUBE-Servo 2 defaults): held
    # every 2 ms the sampled loop is unstable (spectral radius 2.93 of its exact discretisation), every 1 ms it
    # is stable, so the hold here is 1 ms, as a rig running this LQR would need.
    t = np.linspace(0.0, 0.5, 51)
    x0 = [0.0, 0.1, 0.0, 0.0]
    reference = _scipy_hold(lambda x, u: ref.furuta_rhs(x, u, values), delayed.sample, x0, 0.5, 0.001, t)
    run = pendulum.simulate(x0, 0.5, params=furuta.Params(), controller=delayed, sample_time=0.001, n_points=51,
                            rtol=1e-11, atol=1e-11)  # fmt: skip
    np.testing.assert_allclose(run.states, reference, rtol=0, atol=1e-6)
    assert run.info["controller_s"].size == run.info["samples"] == 501
    assert np.all(run.u[run.t < 0.02 - 1e-9] == 0.0) and np.any(run.u[run.t > 0.02] != 0.0)
    # the continuous run is the limit of short holds, to first order in the sample time
    continuous = pendulum.simulate(x0, 0.5, params=furuta.Params(), controller=lqr, n_points=51, rtol=1e-11,
                                   atol=1e-11)  # fmt: skip
    errors = [
        np.abs(
            pendulum.simulate(x0, 0.5, params=furuta.Params(), controller=lqr, sample_time=h, n_points=51,
                              rtol=1e-11, atol=1e-11).states - continuous.states
        ).max()
        for h in (0.0004, 0.0002, 0.0001)
    ]  # fmt: skip
    assert errors[0] > errors[1] > errors[2]
    assert 1.6 < errors[0] / errors[1] < 2.5 and 1.6 < errors[1] / errors[2] < 2.5


def test_a_held_run_stops_on_the_track_edge_and_runs_away_as_a_continuous_one():
    x0 = [0.01, math.pi, 0.0, 0.0]
    free = pendulum.simulate(x0, 1.0, sample_time=0.002, n_points=10_001, rtol=1e-11, atol=1e-11)
    x_max = 0.5 * float(np.abs(free.x).max())
    edge = pendulum.simulate(x0, 1.0, sample_time=0.002, x_max=x_max, rtol=1e-11, atol=1e-11)
    assert edge.status == "off-track" and abs(abs(edge.x[-1]) - x_max) < 1e-9
    first = float(free.t[np.argmax(np.abs(free.x) > x_max)])
    assert first - 1e-4 <= edge.t[-1] <= first
    away = pendulum.simulate([0.01, -2.414, 0, 0], 10.0, sample_time=0.005)
    assert away.status == "diverged" and away.t[-1] < 10.0


def test_bad_sample_times_and_options_are_named():
    with pytest.raises(InputError, match="sample_time must be a positive"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, sample_time=0.0)
    with pytest.raises(InputError, match="longer than t_final"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, sample_time=2.0)
    with pytest.raises(InputError, match=r"sample_time runs with method='cvodes'.*'rk4'"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, sample_time=0.01, method="rk4")
    with pytest.raises(InputError, match="dt is RK4's step"):
        pendulum.simulate([0, 0.1, 0, 0], 1.0, sample_time=0.01, dt=1e-3)


def test_a_controller_with_only_sample_runs_held_and_asks_for_a_sample_time():
    lqr = pendulum.LQR(params=pendulum.Params())

    class Held:
        """The LQR as a sampled-only controller: no CasADi law, only sample(t, state)."""

        name, x_ref, plant = "held", 0.0, pendulum.plant("cartpole")

        def sample(self, _t, state):
            return lqr.force(state)

    assert isinstance(Held(), pendulum.model.SampledController)
    held = pendulum.simulate([0, 0.1, 0, 0], 3.0, controller=Held(), sample_time=0.01, n_points=31)
    same = pendulum.simulate([0, 0.1, 0, 0], 3.0, controller=lqr, sample_time=0.01, n_points=31)
    np.testing.assert_array_equal(held.states, same.states)
    with pytest.raises(InputError, match=r"controller 'held' is sampled.*give sample_time="):
        pendulum.simulate([0, 0.1, 0, 0], 3.0, controller=Held())
    with pytest.raises(pendulum.errors.InputTypeError, match="written for the 'cartpole' plant"):
        pendulum.simulate([0, 0.1, 0, 0], 3.0, controller=Held(), params=pendulum.plant("furuta").Params(),
                          sample_time=0.01)  # fmt: skip
