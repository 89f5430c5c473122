"""Reward-free benchmark environments for sb3-rfpg, installed as ``sb3_rfpg_envs``.

Importing this package registers the environments with Gymnasium, as ``gymnasium/envs/__init__.py`` does.
"""

from gymnasium.envs.registration import register

from sb3_rfpg_envs.continuous_frozen_lake import ContinuousFrozenLakeEnv
from sb3_rfpg_envs.goal_lake import GoalFrozenLakeEnv

__all__ = ["ContinuousFrozenLakeEnv", "GoalFrozenLakeEnv"]

# The shortest safe path from S to G is about 6 cells (20 steps at 0.3 cells per step) on the 4x4 lake
# and about 14 cells (50 steps) on the 8x8 lake: the time limits leave a factor of 4 or more.
register(
    id="ContinuousFrozenLake-v0",
    entry_point="sb3_rfpg_envs.continuous_frozen_lake:ContinuousFrozenLakeEnv",
    kwargs={"map_name": "4x4"},
    max_episode_steps=100,
    reward_threshold=0.9,
)

register(
    id="ContinuousFrozenLake8x8-v0",
    entry_point="sb3_rfpg_envs.continuous_frozen_lake:ContinuousFrozenLakeEnv",
    kwargs={"map_name": "8x8"},
    max_episode_steps=200,
    reward_threshold=0.9,
)

# The same lakes as goal-conditioned tasks (Dict observations, compute_reward) for the baselines with HER
register(
    id="ContinuousFrozenLakeGoal-v0",
    entry_point="sb3_rfpg_envs.goal_lake:GoalFrozenLakeEnv",
    kwargs={"map_name": "4x4"},
    max_episode_steps=100,
    reward_threshold=0.9,
)

register(
    id="ContinuousFrozenLakeGoal8x8-v0",
    entry_point="sb3_rfpg_envs.goal_lake:GoalFrozenLakeEnv",
    kwargs={"map_name": "8x8"},
    max_episode_steps=200,
    reward_threshold=0.9,
)

# Gymnasium's own tasks made reward-free by StateQuantityWrapper (envs/reward_free.py): the same dynamics, time
# limits and reward thresholds as the originals, and the original reward passes through for the baselines.
register(
    id="RewardFreeMountainCarContinuous-v0",
    entry_point="sb3_rfpg_envs.reward_free:make_mountain_car",
    max_episode_steps=999,
    reward_threshold=90.0,
)

register(
    id="RewardFreeLunarLanderContinuous-v3",
    entry_point="sb3_rfpg_envs.reward_free:make_lunar_lander",
    max_episode_steps=1000,
    reward_threshold=200.0,
)

register(
    id="RewardFreeCartPoleContinuous-v1",
    entry_point="sb3_rfpg_envs.reward_free:make_cartpole",
    max_episode_steps=500,
    reward_threshold=475.0,
)
