"""Gymnasium environments: steps per second of ``pendulum.envs`` against Gymnasium's own ``CartPole-v1``.

Run with ``python -m bench envs`` (or ``python -m bench.envs``, which prints and writes nothing).

Single copy: ``gymnasium.make("pendulum/CartPoleSwingUp-v0")`` against ``gymnasium.make("CartPole-v1")``
(its pure-Python step), both under ``gymnasium.make``'s wrappers, :data:`STEPS` steps of random
actions drawn beforehand, reset when an episode ends.  Vector: ``CartPoleVector`` with N copies
against Gymnasium's numpy ``CartPoleVectorEnv`` (``make_vec(..., vectorization_mode="vector_entry_point")``),
for each N of :data:`VECTOR_SIZES`.  Equal repetitions, interleaved (:func:`bench.timing.interleaved`);
the first call (construction, the compiled library loaded from its disk cache, reset and one step)
is reported apart.

Not at equal accuracy, and not the same plant: ``CartPole-v1`` takes one explicit Euler step of 0.02 s;
a step here is DOP853 at rtol = atol = 1e-10 over the period, whose error against SciPy's DOP853
(rtol 1e-10, atol 1e-12) on :data:`ACCURACY_SAMPLES` random states and actions is reported.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ACCURACY_SAMPLES", "REPEATS", "STEPS", "VECTOR_SIZES", "VECTOR_STEPS", "accuracy", "run"]

#: Steps of one timed call of a single environment.
STEPS = 2000
#: Vector steps of one timed call, and the numbers of copies.
VECTOR_STEPS = 100
VECTOR_SIZES = (256, 1024)
#: Steady-state calls per contender.
REPEATS = 5
#: Random (state, action) pairs of the accuracy check.
ACCURACY_SAMPLES = 100


def accuracy(n: int = ACCURACY_SAMPLES, seed: int = 0) -> float:
    """Largest error of a step's next state against SciPy's DOP853 (rtol 1e-10, atol 1e-12) of eqs. (1)-(2)."""
    from scipy.integrate import solve_ivp

    from pendulum import Params
    from pendulum.envs import CartPole
    from tests import reference_model

    rng = np.random.default_rng(seed)
    env, plant, worst = CartPole(), Params().vector(), 0.0
    for _ in range(n):
        state = np.array([rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi), rng.uniform(-2, 2), rng.uniform(-8, 8)])
        action = rng.uniform(-1, 1)
        env.reset(options={"state": state})
        got = env.step(np.array([action]))[4]["state"]
        want = solve_ivp(
            lambda t, s, a=action: reference_model.open_loop(s, env.u_max * a, plant), (0.0, env.period), state,
            method="DOP853", rtol=1e-10, atol=1e-12,
        ).y[:, -1]  # fmt: skip
        worst = max(worst, float(np.abs(got - want).max()))
    return worst


class _Single:
    """One environment of ``gymnasium.make(env_id)``, stepped with pre-drawn random actions."""

    def __init__(self, env_id: str, steps: int) -> None:
        self.env_id, self.steps, self.env = env_id, steps, None

    def first(self) -> None:
        import gymnasium

        import pendulum.envs  # noqa: F401  (registers the ids)

        self.env = gymnasium.make(self.env_id)
        self.env.reset(seed=0)
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(self.steps)]
        self.env.step(self.actions[0])

    def __call__(self) -> None:
        env = self.env
        for action in self.actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()


class _Vector:
    """A vector environment of ``gymnasium.make_vec(env_id, num_envs, "vector_entry_point")``."""

    def __init__(self, env_id: str, num_envs: int, steps: int) -> None:
        self.env_id, self.num_envs, self.steps, self.env = env_id, num_envs, steps, None

    def first(self) -> None:
        import gymnasium

        import pendulum.envs  # noqa: F401

        self.env = gymnasium.make_vec(self.env_id, num_envs=self.num_envs, vectorization_mode="vector_entry_point")
        self.env.reset(seed=0)
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(self.steps)]
        self.env.step(self.actions[0])

    def __call__(self) -> None:
        for actions in self.actions:
            self.env.step(actions)  # next-step autoreset inside


def run() -> dict:
    """Measure, print and return the results for ``bench/results.json``."""
    from bench import timing

    contenders, steps = {}, {}
    for name, env_id in (("pendulum", "pendulum/CartPoleSwingUp-v0"), ("gymnasium", "CartPole-v1")):
        contenders[(name, 1)] = _Single(env_id, STEPS)
        steps[(name, 1)] = STEPS
        for n in VECTOR_SIZES:
            contenders[(name, n)] = _Vector(env_id, n, VECTOR_STEPS)
            steps[(name, n)] = VECTOR_STEPS * n
    timings, results = timing.interleaved(
        dict(contenders), REPEATS, first_calls={key: c.first for key, c in contenders.items()}
    )
    failed = {f"{k[0]} x{k[1]}": repr(r) for k, r in results.items() if isinstance(r, Exception)}
    sides = {}
    for (name, n), t in timings.items():
        sides[f"{name} x{n}"] = {
            "env": "pendulum/CartPoleSwingUp-v0" if name == "pendulum" else "CartPole-v1",
            "copies": n,
            "steps_per_s": steps[(name, n)] / t.best,
            "steps_per_s_median": steps[(name, n)] / t.median,
            **t.as_dict(),
        }
    error = accuracy()
    print(f"  pendulum step vs SciPy DOP853: max state error {error:.2e} over {ACCURACY_SAMPLES} random steps")
    for label, side in sides.items():
        print(
            f"  {label:>16}: {side['steps_per_s']:12,.0f} steps/s (median {side['steps_per_s_median']:,.0f}); "
            f"first call {side['first_call_s'] * 1e3:8.1f} ms"
        )
    for n in (1, *VECTOR_SIZES):
        mine, theirs = sides.get(f"pendulum x{n}"), sides.get(f"gymnasium x{n}")
        if mine and theirs:
            print(f"  x{n}: pendulum / CartPole-v1 = {mine['steps_per_s'] / theirs['steps_per_s']:.2f}")
    for label, problem in failed.items():
        print(f"  {label}: failed: {problem}")
    return {
        "steps": STEPS,
        "vector_steps": VECTOR_STEPS,
        "repeats": REPEATS,
        "max_error_vs_scipy": error,
        "sides": sides,
        "failed": failed,
    }


if __name__ == "__main__":
    run()
