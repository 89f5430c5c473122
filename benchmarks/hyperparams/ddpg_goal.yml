# DDPG with the reward a practitioner writes for the lake, r = 10 w - d / n per step (d: the distance to the centre
# of the goal cell; envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_goal.yml
# The goal is worth more than any walk costs, and a hole costs more than the walk it saves (unlike eq. 1 with a
# terminal +-1, ddpg_shaped.yml). Only the training env is shaped: evaluation keeps the sparse reward r = w.
ContinuousFrozenLake-v0:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random
    reward: goal_distance

ContinuousFrozenLake8x8-v0:
  n_timesteps: 40000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random
    reward: goal_distance
