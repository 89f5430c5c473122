"""How often random actions reach the goal: the paper's condition (2) in §3.1.

Two random policies: a uniformly random action at every step, and the held random actions of RFPG's all-random phase
(``explore_until_outcome`` with ``random_action_repeat=100``: each uniformly random action lasts a duration drawn from
a zeta distribution, up to 100 steps). The lakes are the registered ones, from the fixed and from random starts, and
an open lake with no holes (``OPEN_LAKE``), whose goal in the far corner no random walk of single steps reaches in its
150 steps. Writes ``benchmarks/results/random_policy.md``::

    python -m benchmarks.studies.random_policy --episodes 2000
"""

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg_envs.continuous_frozen_lake import OPEN_MAP

ENV_IDS = ("ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0")
# The open lake with 150 steps per episode
OPEN_LAKE = {"desc": OPEN_MAP, "max_episode_steps": 150}
# The longest that RFPG's default all-random phase holds a random action (random_action_repeat)
HELD_STEPS = 100


def episode_outcomes(env: gym.Env, new_policy: Callable[[], Callable], episodes: int, seed: int = 0) -> dict[str, float]:
    """
    Fractions of episodes ending in the goal, a hole or the time limit.

    :param env: a lake, reset with ``seed + episode`` before each episode
    :param new_policy: makes the policy of one episode, a function of the observation that returns the action
    """
    outcomes = {"goal": 0, "hole": 0, "time limit": 0}
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        policy = new_policy()
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(policy(obs))
        outcomes["goal" if info["is_success"] else "hole" if terminated else "time limit"] += 1
    return {key: value / episodes for key, value in outcomes.items()}


def held_random_actions(env: gym.Env, rng: np.random.Generator, longest: int = HELD_STEPS) -> Callable[[], Callable]:
    """Makes the policy of one episode: uniformly random actions, each held for min(zeta(2), ``longest``) steps."""

    def new_policy() -> Callable:
        held = {"steps_left": 0, "action": None}

        def policy(obs: Any) -> np.ndarray:
            if held["steps_left"] == 0:
                held["steps_left"], held["action"] = min(int(rng.zipf(2.0)), longest), env.action_space.sample()
            held["steps_left"] -= 1
            return held["action"]

        return policy

    return new_policy


def random_policy_outcomes(
    env_id: str, episodes: int, seed: int = 0, held: bool = False, **env_kwargs: Any
) -> dict[str, float]:
    """
    Fractions of episodes of a random policy ending in the goal, a hole or the time limit.

    :param held: held random actions (``held_random_actions``) instead of a uniformly random action at every step
    """
    env = gym.make(env_id, **env_kwargs)
    env.action_space.seed(seed)
    if held:
        return episode_outcomes(env, held_random_actions(env, np.random.default_rng(seed)), episodes, seed)
    return episode_outcomes(env, lambda: lambda obs: env.action_space.sample(), episodes, seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--output", type=Path, default=Path(__file__).parents[1] / "results" / "random_policy.md")
    args = parser.parse_args()

    lines = [
        f"# Random policies ({args.episodes} episodes each, 10 % slip, default speed)",
        "",
        "Written by `python -m benchmarks.studies.random_policy`. Uniform: a uniformly random action at every step; held: "
        f"each uniformly random action held for min(zeta(2), {HELD_STEPS}) steps, as in RFPG's all-random phase. "
        "The open lake is `ContinuousFrozenLake-v0` with `desc` a 6x6 map with no holes (start and goal in opposite "
        f"corners) and {OPEN_LAKE['max_episode_steps']} steps per episode.",
        "",
        "| env | start | policy | goal | hole | time limit |",
        "|---|---|---|---|---|---|",
    ]
    # (the table's name, the env id, the start, the env kwargs)
    tasks = [(env_id, env_id, start, {"start": start}) for env_id in ENV_IDS for start in ("fixed", "random")]
    tasks.append(("open 6x6 lake", "ContinuousFrozenLake-v0", "fixed", OPEN_LAKE))
    for name, env_id, start, env_kwargs in tasks:
        for held in (False, True):
            fractions = random_policy_outcomes(env_id, args.episodes, held=held, **env_kwargs)
            cells = " | ".join(f"{100 * fractions[key]:.2f} %" for key in ("goal", "hole", "time limit"))
            lines.append(f"| {name} | {start} | {'held' if held else 'uniform'} | {cells} |")
            print(lines[-1], flush=True)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
