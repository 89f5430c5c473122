"""How often a uniformly random policy reaches the goal: the paper's condition (2) in §3.1.

Writes ``benchmarks/results/random_policy.md``::

    python -m benchmarks.random_policy --episodes 2000
"""

import argparse
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym

import sb3_rfpg_envs  # noqa: F401  (registers the environments)

ENV_IDS = ("ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0")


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


def random_policy_outcomes(env_id: str, start: str, episodes: int, seed: int = 0) -> dict[str, float]:
    """Fractions of episodes of a uniformly random policy ending in the goal, a hole or the time limit."""
    env = gym.make(env_id, start=start)
    env.action_space.seed(seed)
    return episode_outcomes(env, lambda: lambda obs: env.action_space.sample(), episodes, seed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--output", type=Path, default=Path(__file__).parent / "results" / "random_policy.md")
    args = parser.parse_args()

    lines = [
        f"# A uniformly random policy ({args.episodes} episodes each, 10 % slip, default speed)",
        "",
        "Written by `python -m benchmarks.random_policy`.",
        "",
        "| env | start | goal | hole | time limit |",
        "|---|---|---|---|---|",
    ]
    for env_id in ENV_IDS:
        for start in ("fixed", "random"):
            fractions = random_policy_outcomes(env_id, start, args.episodes)
            cells = " | ".join(f"{100 * fractions[key]:.1f} %" for key in ("goal", "hole", "time limit"))
            lines.append(f"| {env_id} | {start} | {cells} |")
            print(lines[-1], flush=True)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
