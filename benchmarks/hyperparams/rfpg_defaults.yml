# RFPG with its defaults on every task of the suites: python -m benchmarks.suite --suite defaults_fetch_reach
# Each entry holds what the task itself fixes and nothing that tunes RFPG: the training length, the policy for the
# observation space, the env's own kwargs (training from random starts on the lakes) and, where the env reports no
# state quantity itself, the wrapper that says what w is (a target within the env's own success distance).
ContinuousFrozenLake-v0:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  env_kwargs:
    start: random

ContinuousFrozenLake8x8-v0:
  n_timesteps: 40000
  policy: 'MlpPolicy'
  env_kwargs:
    start: random

RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'

RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'

RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'

FetchReach-v4:
  n_timesteps: 20000
  policy: 'MultiInputPolicy'
  env_wrapper: sb3_rfpg.GoalStateQuantityWrapper

ContinuousFrozenLakeGoal-v0:
  n_timesteps: 20000
  policy: 'MultiInputPolicy'
  env_kwargs:
    start: random

ContinuousFrozenLakeGoal8x8-v0:
  n_timesteps: 50000
  policy: 'MultiInputPolicy'
  env_kwargs:
    start: random

PointMaze_Medium-v3: &point-maze
  n_timesteps: 100000
  policy: 'MultiInputPolicy'
  env_wrapper:
    - sb3_rfpg.GoalStateQuantityWrapper:
        distance_threshold: 0.45

PointMaze_UMaze-v3:
  <<: *point-maze
  n_timesteps: 30000
