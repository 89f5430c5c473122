"""How far apart the scales of P's change targets are on each suite task, as a rule for ``standardize_deltas`` would read them.

P regresses each coordinate's change (s' - s) in the observation space's half-widths (eq. 7), after the standardisation
of the coordinates with an infinite bound. Where those changes differ in scale by orders of magnitude the squared
error is the large coordinates', which is what ``standardize_deltas`` remedies on the lander. A rule that switched it
on by itself would read the spread of the scales after the warm-up. This measures that spread: RFPG with its defaults
(and ``standardize_deltas`` on, so that the targets are P's own) takes ``--steps`` steps of held random actions, its
warm-up, and the standard deviation of each coordinate's change target over the stored transitions is read, with the
ratio of the largest to the smallest among the coordinates that change. Writes ``benchmarks/results/delta_scales.md``::

    python -m benchmarks.studies.delta_scales
"""

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

import benchmarks.zoo  # noqa: F401  (registers Gymnasium-Robotics' goal tasks)
import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg import RFPG, GoalStateQuantityWrapper

RESULTS = Path(__file__).parents[1] / "results"
# The suites' tasks with the env kwargs and wrappers of their defaults entries (benchmarks/hyperparams/rfpg.yml)
TASKS: dict[str, tuple[str, dict[str, Any], Any]] = {
    "4x4 lake": ("ContinuousFrozenLake-v0", {"start": "random"}, None),
    "8x8 lake": ("ContinuousFrozenLake8x8-v0", {"start": "random"}, None),
    "MountainCar": ("RewardFreeMountainCarContinuous-v0", {}, None),
    "CartPole": ("RewardFreeCartPoleContinuous-v1", {}, None),
    "the lander": ("RewardFreeLunarLanderContinuous-v3", {}, None),
    "4x4 goal lake": ("ContinuousFrozenLakeGoal-v0", {"start": "random"}, None),
    "8x8 goal lake": ("ContinuousFrozenLakeGoal8x8-v0", {"start": "random"}, None),
    "FetchReach": ("FetchReach-v4", {}, GoalStateQuantityWrapper),
    "PointMaze UMaze": ("PointMaze_UMaze-v3", {}, lambda env: GoalStateQuantityWrapper(env, distance_threshold=0.45)),
}
# A change whose standard deviation is below this is no change (the desired goal of a goal task)
STILL = 1e-6


def change_scales(env_id: str, env_kwargs: dict[str, Any], wrapper: Any, steps: int, seed: int) -> np.ndarray:
    """The standard deviation of each coordinate's change target of P over ``steps`` steps of RFPG's warm-up."""
    env = make_vec_env(env_id, n_envs=1, seed=seed, env_kwargs=env_kwargs, wrapper_class=wrapper)
    policy = "MultiInputPolicy" if isinstance(env.observation_space, gym.spaces.Dict) else "MlpPolicy"
    model = RFPG(policy, env, learning_starts=steps, policy_kwargs={"standardize_deltas": True}, seed=seed)
    model.learn(steps)
    if model.observation_statistics is not None:
        model.policy.standardize_unbounded(model.observation_statistics)
    samples = model.replay_buffer.sample(model.replay_buffer.size())
    with th.no_grad():
        targets = model.predictor.delta_target(samples.observations, samples.next_observations)
    return targets.std(dim=0).numpy()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=5_000, help="warm-up steps of held random actions per task")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--output", type=Path, default=RESULTS / "delta_scales.md")
    args = parser.parse_args()
    th.set_num_threads(1)
    rows = []
    for name, (env_id, env_kwargs, wrapper) in TASKS.items():
        ratios, scales = [], []
        for seed in args.seeds:
            std = change_scales(env_id, env_kwargs, wrapper, args.steps, seed)
            changing = std[std > STILL]
            ratios.append(changing.max() / changing.min())
            scales.append(std)
        mean_scales = np.mean(scales, axis=0)
        shown = ", ".join(f"{value:.4f}" for value in mean_scales)
        spread = " / ".join(f"{ratio:.0f}" for ratio in ratios)
        rows.append(f"| {name} | `{env_id}` | {len(mean_scales)} | {shown} | {spread} |")
        print(rows[-1], flush=True)
    lines = [
        "# The spread of P's change scales after the warm-up",
        "",
        f"Written by `python -m benchmarks.studies.delta_scales`: RFPG's defaults take {args.steps} steps of held random "
        f"actions (the warm-up) on seeds {', '.join(map(str, args.seeds))}; **scales**: the standard deviation of each "
        "coordinate's change target of P over the stored transitions (in half-widths, after the standardisation of the "
        "coordinates with an infinite bound; the observation's coordinates in order, a goal task's desired goal last), "
        "the mean over seeds; **largest / smallest**: the ratio of the largest to the smallest among the coordinates that "
        "change, by seed.",
        "",
        "| task | env | coordinates | scales | largest / smallest |",
        "|---|---|---|---|---|",
        *rows,
        "",
    ]
    args.output.write_text("\n".join(lines))
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
