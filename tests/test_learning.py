"""Learning checks: RFPG must actually solve the 4x4 lake, with no reward.

``test_learns_the_lake`` is CI-sized (7,500 steps, about 30 s on one core): it fails if learning is broken.
With the defaults, seed 0 is at 94 % after 7,500 steps (`benchmarks/results/ablation/default.json`).
The slow test runs the benchmark protocol on two more seeds.
"""

import gymnasium as gym
import pytest

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg import RFPG


def success_rate(model: RFPG, n_episodes: int = 20) -> float:
    """Success of the deterministic policy from the fixed start, with the 10 % slip."""
    env = gym.make("ContinuousFrozenLake-v0")
    successes = 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=1000 + episode)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
        successes += info["is_success"]
    return successes / n_episodes


def train(seed: int, n_steps: int, **kwargs) -> RFPG:
    model = RFPG("MlpPolicy", gym.make("ContinuousFrozenLake-v0", start="random"), seed=seed, **kwargs)
    return model.learn(n_steps)


def test_learns_the_lake():
    assert success_rate(train(seed=0, n_steps=7_500)) >= 0.8


def test_broken_value_propagation_does_not_learn():
    # The check above can fail: with gamma = 0 the value of the goal never reaches the start
    assert success_rate(train(seed=0, n_steps=3_000, gamma=0.0)) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_learns_the_lake_benchmark_protocol(seed):
    assert success_rate(train(seed=seed, n_steps=20_000), n_episodes=50) >= 0.9
