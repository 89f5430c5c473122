"""
Where a goal-conditioned RFPG model of the goal lake misses: the episodes of its deterministic policy (with its own
waypoints, if it plans) from the fixed start towards random goals, with A and with A-target deployed, and for each miss
of the model's own deterministic actions how it ended, where the ball stopped and how far it moved over the last 30
steps. At the first miss that ends at rest, G(P(s, a)) over a grid of actions towards the goal that A was given there
(the waypoint, if any), against G(P(s, A(s))). Prints its results::

    python -m benchmarks.studies.stalls MODEL.zip [N_EPISODES] [ENV_ID]
    python -m benchmarks.studies.stalls model.zip 40

MODEL.zip is a model the zoo saved, such as a suite run's final one (``runs/<algo>/<task>/seed_<n>/.../<env id>.zip``).
The episodes use env seeds 1,000 on.
"""

import sys

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg import RFPG

# The ball is at rest where it moved less than this over the last STILL_STEPS steps (cells)
STILL, STILL_STEPS = 0.01, 30
# Actions per coordinate of the grid of G(P(s, a))
GRID = 9


def cell_distance(position: np.ndarray, goal: np.ndarray) -> float:
    """The distance from ``position`` to the cell of ``goal`` (0 inside it)."""
    low = np.floor(goal)
    return float(np.linalg.norm(np.maximum(0.0, np.maximum(low - position, position - (low + 1.0)))))


def episode(model: RFPG, env: DummyVecEnv, seed: int) -> dict:
    """One episode of the deterministic policy: its end, the goal, the path and the observation A acted on last."""
    env.seed(seed)
    obs = env.reset()
    goal = obs["desired_goal"][0].copy()
    positions, last = [], obs
    while True:
        last = obs
        action, _ = model.predict(obs, deterministic=True)
        obs, _, dones, infos = env.step(action)
        final = infos[0]["terminal_observation"] if dones[0] else {key: value[0] for key, value in obs.items()}
        positions.append(np.asarray(final["achieved_goal"]).copy())
        if dones[0]:
            return {"w": infos[0]["state_quantity"], "goal": goal, "positions": np.array(positions), "last": last}


def action_grid(model: RFPG, obs: dict) -> None:
    """G(P(s, a)) over a grid of actions towards the goal A is given at ``obs``, and A's own."""
    layout = model.policy.goal_layout
    flat = layout.flatten({key: th.as_tensor(value, dtype=th.float32) for key, value in obs.items()})
    given = flat if model.planner is None else model.planner.retarget(flat)
    axis = th.linspace(-1.0, 1.0, GRID)
    actions = th.cartesian_prod(axis, axis)
    with th.no_grad():
        values = model.value_net(model.predictor(given.repeat(len(actions), 1), actions)).min(dim=1).values
        own = model.actor(given)
        own_value = model.value_net(model.predictor(given, own)).min(dim=1).values.item()
    position, target = given[0, layout.achieved].numpy(), given[0, layout.desired].numpy()
    towards = actions @ th.as_tensor(target - position) > 0
    print(
        f"  at {position.round(2)} towards {target.round(2)}: A(s) = {own.numpy().round(3)[0]}, "
        f"G(P(s, A(s))) = {own_value:.3f}; over {len(actions)} actions G(P(s, a)) from {values.min():.3f} to "
        f"{values.max():.3f}, towards the goal {values[towards].min():.3f}-{values[towards].max():.3f}"
    )


def main() -> None:
    th.set_num_threads(1)
    path = sys.argv[1]
    n_episodes = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    env_id = sys.argv[3] if len(sys.argv) > 3 else "ContinuousFrozenLakeGoal8x8-v0"
    env = DummyVecEnv([lambda: gym.make(env_id, goal="random", start="fixed")])
    model = RFPG.load(path, env=env, device="cpu")
    # The same episodes with A and with A-target, the Polyak average of A, deployed; the misses are those of the
    # model's own deterministic actions
    deployed = model.policy.predict_with_target
    by_actor = {}
    for predict_with_target in (False, True):
        model.policy.predict_with_target = predict_with_target
        by_actor[predict_with_target] = [episode(model, env, 1_000 + index) for index in range(n_episodes)]
        share = np.mean([result["w"] == 1 for result in by_actor[predict_with_target]])
        print(f"{path}, {'A-target' if predict_with_target else 'A'}: {share:.1%} of {n_episodes} episodes at their goal")
    model.policy.predict_with_target = deployed
    episodes = by_actor[bool(deployed)]
    gridded = False
    for index, result in enumerate(episodes):
        if result["w"] == 1:
            continue
        positions = result["positions"]
        tail = positions[-STILL_STEPS:]
        moved = np.abs(tail - tail[0]).max()
        end = {-1: "a failure", 0: "the time limit"}[result["w"]]
        print(
            f"episode {index}: {end} after {len(positions)} steps, goal {result['goal']}, ball at "
            f"{positions[-1].round(2)}, {cell_distance(positions[-1], result['goal']):.2f} from the goal's cell, "
            f"moved {moved:.2f} over the last {STILL_STEPS} steps"
        )
        if not gridded and result["w"] == 0 and moved < STILL:
            action_grid(model, result["last"])
            gridded = True


if __name__ == "__main__":
    main()
