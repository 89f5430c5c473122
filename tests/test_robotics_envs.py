"""Gymnasium-Robotics' goal tasks are created and wrapped for RFPG (a new mujoco release that breaks them fails here)."""

import gymnasium as gym
import numpy as np
import pytest

from sb3_rfpg import RFPG, GoalStateQuantityWrapper

gymnasium_robotics = pytest.importorskip("gymnasium_robotics")
gym.register_envs(gymnasium_robotics)

TASKS = {
    "FetchReach-v4": {},
    "FetchPush-v4": {},
    "PointMaze_UMaze-v3": {"continuing_task": False},
    "PointMaze_Medium-v3": {"continuing_task": False},
}
# PointMaze counts a goal as reached within 0.45 of it; Fetch has its own distance_threshold
THRESHOLDS = {"FetchReach-v4": None, "FetchPush-v4": None, "PointMaze_UMaze-v3": 0.45, "PointMaze_Medium-v3": 0.45}


@pytest.mark.parametrize("env_id", TASKS)
def test_task_is_created_and_wrapped(env_id):
    env = GoalStateQuantityWrapper(gym.make(env_id, **TASKS[env_id]), distance_threshold=THRESHOLDS[env_id])
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    for _ in range(3):
        obs, reward, _, _, info = env.step(env.action_space.sample())
    assert info["state_quantity"] in (0, 1)
    # w is +1 exactly where the env's own sparse reward says success (Fetch: 0 against -1, PointMaze: 1 against 0)
    achieved = np.stack([obs["achieved_goal"], obs["desired_goal"], obs["desired_goal"] + 1.0])
    desired = np.broadcast_to(obs["desired_goal"], achieved.shape)
    w = env.compute_state_quantity(achieved, desired, None)
    success_reward = 0.0 if env_id.startswith("Fetch") else 1.0
    reward = env.unwrapped.compute_reward(achieved, desired, [{}] * 3)
    np.testing.assert_array_equal(w == 1, reward == success_reward)


def test_rfpg_runs_on_fetch_reach():
    model = RFPG(
        "MultiInputPolicy",
        GoalStateQuantityWrapper(gym.make("FetchReach-v4")),
        learning_starts=100,
        batch_size=32,
        policy_kwargs=dict(net_arch=[16, 16]),
        seed=0,
    )
    model.learn(200)
    assert model._outcome_known
