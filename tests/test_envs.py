"""The Gymnasium environments (``pendulum.envs``, the ``[gym]`` extra): API, physics, reward, vector, limits."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason='the gym extra is not installed: pip install -e ".[gym]"')
scipy_integrate = pytest.importorskip("scipy.integrate")

import pendulum  # noqa: E402
import pendulum.envs  # noqa: E402
from pendulum.envs import CartPole, CartPoleVector  # noqa: E402
from tests import reference_model  # noqa: E402

SWINGUP, BALANCE = "pendulum/CartPoleSwingUp-v0", "pendulum/CartPoleBalance-v0"


def _reference_step(state, force, period=0.02):
    """SciPy's DOP853 over one period of the hand-written eqs. (1)-(2) under a constant force (the paper's plant)."""
    plant = pendulum.Params().vector()
    solution = scipy_integrate.solve_ivp(
        lambda t, s: reference_model.open_loop(s, force, plant), (0.0, period), state,
        method="DOP853", rtol=1e-10, atol=1e-12,
    )  # fmt: skip
    return solution.y[:, -1]


def test_importing_pendulum_does_not_import_gymnasium():
    code = "import sys, pendulum; print('gymnasium' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"


def test_without_gymnasium_the_import_error_names_the_extra():
    code = "import sys; sys.modules['gymnasium'] = None; import pendulum.envs"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode != 0
    assert (
        'ImportError: pendulum.envs needs Gymnasium, which is not installed: pip install "pendulum-swingup[gym]"'
        in (result.stderr)
    )


def test_both_tasks_are_registered_with_a_time_limit_of_1000_steps_and_a_vector_entry_point():
    for env_id in (SWINGUP, BALANCE):
        spec = gymnasium.spec(env_id)
        assert spec.max_episode_steps == 1000
        assert spec.vector_entry_point == "pendulum.envs:CartPoleVector"
        assert isinstance(gymnasium.make(env_id).unwrapped, CartPole)


@pytest.mark.parametrize("env_id", [SWINGUP, BALANCE])
def test_gymnasiums_env_checker_passes(env_id):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        # The velocities are unbounded, as in Gymnasium's own CartPole (whose checker warns the same): these two
        # warnings, and only these, are expected.
        warnings.filterwarnings("ignore", message=r".*A Box observation space m(ax|in)imum value is -?infinity")
        check_env(gymnasium.make(env_id).unwrapped)


@pytest.mark.parametrize(
    ("state", "action"),
    [
        ([0.01, np.pi, 0.0, 0.0], 1.0),
        ([0.3, 2.5, -0.8, 3.0], -0.35),
        ([-1.0, 0.1, 1.5, -7.0], 0.8),
    ],
)
def test_one_step_equals_scipys_dop853_of_the_reference_equations_under_the_held_force(state, action):
    env = CartPole()
    env.reset(options={"state": state})
    obs, _, terminated, _, info = env.step(np.array([action]))
    expected = _reference_step(np.array(state), 20.0 * action)
    assert not terminated and info["force"] == 20.0 * action
    np.testing.assert_allclose(info["state"], expected, rtol=0, atol=1e-8)
    expected_obs = [expected[0], np.sin(expected[1]), np.cos(expected[1]), expected[2], expected[3]]
    np.testing.assert_allclose(obs, expected_obs, rtol=0, atol=1e-6)


def test_an_action_beyond_one_is_clipped_to_the_force_limit():
    env = CartPole(u_max=5.0)
    env.reset(options={"state": [0.0, np.pi, 0.0, 0.0]})
    _, _, _, _, info = env.step(np.array([3.0]))
    assert info["force"] == 5.0
    np.testing.assert_allclose(info["state"], _reference_step(np.array([0.0, np.pi, 0.0, 0.0]), 5.0), atol=1e-8)


def test_the_reward_is_dm_controls_smooth_cartpole_reward():
    # At x = 2 (the centering margin), a = 1 (the control margin) and thetadot = 5 (the velocity margin), each
    # tolerance is at its value at the margin (0.1, 0, 0.1): upright 0.75 at theta = pi / 3.
    expected = 0.75 * (1 + 0.1) / 2 * (4 + 0) / 5 * (1 + 0.1) / 2
    assert pendulum.envs.swingup_reward([2.0, np.pi / 3, 0.0, 5.0], 1.0) == pytest.approx(expected, rel=1e-12)
    assert pendulum.envs.swingup_reward([0.0, 0.0, 0.0, 0.0], 0.0) == 1.0
    assert pendulum.envs.swingup_reward([0.0, np.pi, 0.0, 0.0], 0.0) == pytest.approx(0.0, abs=1e-15)
    assert pendulum.envs.swingup_reward([0.0, 0.0, 0.0, 0.0], 0.5) == pytest.approx((4 + 0.75) / 5, rel=1e-12)


def test_the_vector_step_equals_n_single_steps():
    rng = np.random.default_rng(3)
    n = 6
    states = np.column_stack(
        [rng.uniform(-1, 1, n), rng.uniform(-np.pi, np.pi, n), rng.uniform(-1, 1, n), rng.uniform(-3, 3, n)]
    )
    states[0] = [2.39, 0.5, 2.0, 0.0]  # goes off the track at the first step
    envs = CartPoleVector(n, threads=2)
    singles = [CartPole() for _ in range(n)]
    envs.reset(options={"state": states})
    for env, state in zip(singles, states, strict=True):
        env.reset(options={"state": state})
    live, done = np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
    for _ in range(3):
        actions = rng.uniform(-1, 1, (n, 1))
        live &= ~done  # a copy done at the last step restarts in the vector env: the single one is not compared
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        for i in np.flatnonzero(live):
            o, r, term, trunc, _ = singles[i].step(actions[i])
            np.testing.assert_allclose(obs[i], o, rtol=0, atol=1e-14)
            assert rewards[i] == pytest.approx(r, rel=1e-14, abs=1e-15)
            assert (terminated[i], truncated[i]) == (term, trunc)
        done = terminated | truncated
    assert live.tolist() == [False] + [True] * (n - 1)  # copy 0 terminated at the first step


def test_reaching_the_end_of_the_track_terminates_the_episode_on_the_edge():
    env = gymnasium.make(SWINGUP, x_max=0.5)
    env.reset(options={"state": [0.49, np.pi, 1.0, 0.0]})
    obs, _, terminated, truncated, _ = env.step(np.array([1.0]))
    assert terminated and not truncated
    assert obs[0] == 0.5


def test_an_episode_is_truncated_at_the_time_limit():
    env = gymnasium.make(BALANCE, max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_the_vector_env_truncates_at_its_time_limit_and_restarts_at_the_next_step():
    envs = gymnasium.make_vec(SWINGUP, num_envs=3, vectorization_mode="vector_entry_point", max_episode_steps=2)
    assert isinstance(envs, CartPoleVector)
    assert envs.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.NEXT_STEP
    envs.reset(seed=1)
    truncations = [envs.step(np.ones((3, 1)))[3].tolist() for _ in range(2)]
    obs, rewards, terminated, truncated, infos = envs.step(np.ones((3, 1)))
    assert truncations == [[False] * 3, [True] * 3]
    assert rewards.tolist() == [0.0] * 3 and not terminated.any() and not truncated.any()
    assert np.all(obs[:, 2] < -0.99) and np.all(infos["force"] == 0.0)  # restarted hanging, not pushed


def test_seeding_gives_reproducible_resets():
    a, b = gymnasium.make(SWINGUP), gymnasium.make(SWINGUP)
    first, second = a.reset(seed=11)[0], b.reset(seed=11)[0]
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, a.reset(seed=12)[0])
    va, vb = CartPoleVector(4), CartPoleVector(4)
    np.testing.assert_array_equal(va.reset(seed=5)[0], vb.reset(seed=5)[0])
    assert len({tuple(row) for row in va.reset(seed=5)[0]}) == 4  # the copies start apart


def test_the_starts_are_hanging_for_the_swingup_and_near_upright_for_the_balance():
    swing = CartPoleVector(50, task="swingup").reset(seed=0)[1]["state"]
    balance = CartPoleVector(50, task="balance").reset(seed=0)[1]["state"]
    assert np.all(np.abs(swing[:, 1] - np.pi) < 0.05)
    assert np.all(np.abs(balance[:, 1]) <= 0.034) and np.all(np.abs(balance[:, 0]) <= 0.1)


def test_render_returns_an_rgb_frame_that_shows_the_state():
    env = gymnasium.make(SWINGUP, render_mode="rgb_array")
    env.reset(options={"state": [0.0, np.pi, 0.0, 0.0]})
    hanging = env.render()
    env.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
    upright = env.render()
    assert hanging.dtype == np.uint8 and hanging.ndim == 3 and hanging.shape[2] == 3
    assert hanging.shape[0] > 100 and hanging.shape[1] > 300
    assert hanging.shape == upright.shape and not np.array_equal(hanging, upright)
    frames = CartPoleVector(2, render_mode="rgb_array")
    frames.reset(seed=0)
    assert [frame.shape for frame in frames.render()] == [hanging.shape] * 2


def test_bad_arguments_raise_and_name_the_remedy():
    with pytest.raises(TypeError, match=r"^params must be a pendulum\.Params"):
        CartPole(params=pendulum.Unified())
    with pytest.raises(ValueError, match="unknown task 'swing'"):
        CartPole(task="swing")
    with pytest.raises(ValueError, match=r"CartPole\.x_max must be positive"):
        CartPole(x_max=0.0)
    env = CartPole(x_max=1.0)
    with pytest.raises(ValueError, match="off the track"):
        env.reset(options={"state": [1.5, 0.0, 0.0, 0.0]})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="the action must be finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match=r"CartPoleVector\.num_envs must be a positive integer"):
        CartPoleVector(0)
