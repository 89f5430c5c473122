"""
The reach of a plan: trained goal-conditioned RFPG models of one task, each evaluated with its deterministic policy
without waypoints and with a ``WaypointPlanner`` for several thresholds (the distance to a goal beyond which it is
planned for, and the longest edge kept, in steps; a third number, where given, is the longest hop from a state to its
waypoint, otherwise the longest edge). Only the evaluation differs: the same model, nodes and episodes.

The nodes are up to 200 farthest-point samples of the achieved goals of ``--node-episodes`` episodes of each model's
own deterministic policy with 30 % of its actions uniformly random (from random starts on the lakes), or with
``--saved-nodes`` the nodes that each model's planner drew in training and saved, which its evaluations plan on; the
evaluation episodes are env seeds 10,000 on, from the task's own starts. Writes ``--output`` (a Markdown table)::

    python -m benchmarks.studies.waypoint_reach --env PointMaze_Medium-v3 --models runs/*/PointMaze_Medium-v3.zip \\
        --settings 60:60 60:40 60:20 30:30 100:100 --episodes 60 --output benchmarks/results/waypoint_reach_medium.md
"""

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import gymnasium_robotics
import numpy as np
import torch as th

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg import RFPG, GoalStateQuantityWrapper
from sb3_rfpg.waypoints import WaypointPlanner

gym.register_envs(gymnasium_robotics)
RANDOM_ACTIONS = 0.3
EVAL_SEED = 10_000


def make_env(env_id: str, training: bool = False) -> gym.Env:
    """The suites' task: PointMaze ending at the goal with w within 0.45 of it, or the goal lake with random goals."""
    if env_id.startswith("PointMaze"):
        return GoalStateQuantityWrapper(gym.make(env_id, continuing_task=False), distance_threshold=0.45)
    kwargs: dict[str, Any] = {"goal": "random", **({"start": "random"} if training else {})}
    return gym.make(env_id, **kwargs)


def visited_states(model: RFPG, env_id: str, n_episodes: int, seed: int = 0) -> th.Tensor:
    """Flat states of ``n_episodes`` of the model's deterministic policy with ``RANDOM_ACTIONS`` of random actions."""
    rng, env, layout = np.random.default_rng(seed), make_env(env_id, training=True), model.policy.goal_layout
    assert layout is not None
    env.action_space.seed(seed)
    states = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=500 + episode)
        done = False
        while not done:
            states.append(layout.flatten({key: value[None] for key, value in obs.items()})[0])
            random = rng.random() < RANDOM_ACTIONS
            action = env.action_space.sample() if random else model.predict(obs, deterministic=True)[0]
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    return th.as_tensor(np.array(states), dtype=th.float32)


def success_rate(model: RFPG, env_id: str, planner: WaypointPlanner | None, n_episodes: int) -> float:
    """The share of ``n_episodes`` evaluation episodes whose deterministic policy reaches the goal."""
    model.policy.goal_planner = None if planner is None else planner.retarget
    env, successes = make_env(env_id), 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=EVAL_SEED + episode)
        done, info = False, dict[str, Any]()
        while not done:
            obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
            done = terminated or truncated
        successes += bool(info.get("is_success", info.get("success", False)))
    return successes / n_episodes


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True, help="PointMaze_*-v3 or ContinuousFrozenLakeGoal*-v0")
    parser.add_argument("--models", nargs="+", type=Path, required=True, help="saved RFPG models of the task")
    parser.add_argument(
        "--settings", nargs="+", required=True, help="thresholds, 'plan beyond:longest edge[:longest hop]' in steps"
    )
    parser.add_argument("--episodes", type=int, default=60, help="evaluation episodes per model and setting")
    parser.add_argument("--node-episodes", type=int, default=10, help="episodes whose states the nodes come from")
    parser.add_argument("--saved-nodes", action="store_true", help="plan on the nodes that each model saved")
    parser.add_argument("--output", type=Path, required=True)
    args = parser.parse_args(argv)

    th.set_num_threads(1)
    settings = [tuple(float(x) for x in setting.split(":")) for setting in args.settings]
    rows = []
    for path in args.models:
        model = RFPG.load(path, env=make_env(args.env), device="cpu")
        saved = model._waypoint_nodes if args.saved_nodes else None
        if args.saved_nodes and saved is None:
            parser.error(f"{path} saved no waypoint nodes: leave out --saved-nodes")
        states = None if args.saved_nodes else visited_states(model, args.env, args.node_episodes)
        rates = [success_rate(model, args.env, None, args.episodes)]
        for min_distance, max_edge, *hop in settings:
            max_hop = hop[0] if hop else max_edge
            planner = WaypointPlanner(model.imagination, saved, max_edge=max_edge, min_distance=min_distance, max_hop=max_hop)
            if states is not None:
                planner.set_nodes(states)
            rates.append(success_rate(model, args.env, planner, args.episodes))
        rows.append((path, rates))
        print(path, [f"{100 * rate:.0f}" for rate in rates], flush=True)

    limit = gym.spec(args.env).max_episode_steps
    header = " | ".join(f"beyond {a:g}, edges ≤ {b:g}" + (f", hops ≤ {hop[0]:g}" if hop else "") for a, b, *hop in settings)
    lines = [
        f"# The reach of a plan on {args.env}",
        "",
        f"Written by `python -m benchmarks.studies.waypoint_reach --env {args.env} --settings {' '.join(args.settings)} "
        f"--episodes {args.episodes} "
        + ("--saved-nodes" if args.saved_nodes else f"--node-episodes {args.node_episodes}")
        + f"` with {len(args.models)} models. Success "
        f"(%) of the deterministic policy over {args.episodes} episodes (env seeds {EVAL_SEED} on), without waypoints "
        f"and with a plan for goals beyond the first number of steps through edges of at most the second (and to a "
        f"waypoint at most the third away); the episodes last at most {limit} steps.",
        "",
        f"| model | none | {header} |",
        "|---|" + "---|" * (len(settings) + 1),
    ]
    for path, rates in rows:
        label = next((part for part in path.parts if part.startswith("seed_")), path.stem)
        lines.append(f"| {label} | " + " | ".join(f"{100 * r:.0f}" for r in rates) + " |")
    means = np.mean([rates for _, rates in rows], axis=0)
    lines.append("| mean | " + " | ".join(f"{100 * r:.1f}" for r in means) + " |")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
