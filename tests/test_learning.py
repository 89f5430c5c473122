"""Learning checks: RFPG must actually solve the lakes, with no reward.

``test_learns_the_lake`` is CI-sized (7,500 steps on the 4x4 lake): it fails if learning is broken.
``test_learns_the_long_lake`` is the long-horizon check: on the 8x8 lake the start is about 50 steps from the goal,
and with the defaults (imagined value targets over ``horizon=5`` steps) seed 4 is at 80 % or more after 14,000 steps,
where one-step targets (``horizon=1``, the other defaults unchanged) are still below 50 % (measured with 0.8: 0 % at
10,000 steps and 100 % from 12,000 to 16,000, against 0 % throughout for ``horizon=1``; 0.6 and 0.7, with a gradient
step per env step, were there by 10,000).
(0.4's defaults were at 100 % there; without the policy-improvement term, 0.3's defaults, at 5,000 steps:
`benchmarks/results/ablation_long_horizon/`.)
The slow tests run the benchmark protocol on more seeds.
"""

import gymnasium as gym
import pytest

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg import RFPG

LAKE4, LAKE8 = "ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"


def success_rate(model: RFPG, env_id: str = LAKE4, n_episodes: int = 20) -> float:
    """Success of the deterministic policy from the fixed start, with the 10 % slip."""
    env = gym.make(env_id)
    successes = 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=1000 + episode)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
        successes += info["is_success"]
    return successes / n_episodes


def train(seed: int, n_steps: int, env_id: str = LAKE4, **kwargs) -> RFPG:
    model = RFPG("MlpPolicy", gym.make(env_id, start="random"), seed=seed, **kwargs)
    return model.learn(n_steps)


def test_learns_the_lake():
    assert success_rate(train(seed=0, n_steps=7_500)) >= 0.8


def test_broken_value_propagation_does_not_learn():
    # The check above can fail: with gamma = 0 the value of the goal never reaches the start
    assert success_rate(train(seed=0, n_steps=3_000, gamma=0.0)) < 0.5


def test_learns_the_long_lake():
    assert success_rate(train(seed=4, n_steps=14_000, env_id=LAKE8), env_id=LAKE8) >= 0.8


def test_one_step_targets_are_too_slow_for_the_long_lake():
    # The check above can fail: with one-step value targets the goal's value has not reached the start by then
    assert success_rate(train(seed=4, n_steps=14_000, env_id=LAKE8, horizon=1), env_id=LAKE8) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_learns_the_lake_benchmark_protocol(seed):
    assert success_rate(train(seed=seed, n_steps=20_000), n_episodes=50) >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3])
def test_learns_the_long_lake_benchmark_protocol(seed):
    assert success_rate(train(seed=seed, n_steps=10_000, env_id=LAKE8), env_id=LAKE8, n_episodes=50) >= 0.9
