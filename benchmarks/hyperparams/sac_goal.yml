# SAC with the reward a practitioner writes for the lake, r = 10 w - d / n per step (the design of ddpg_goal.yml;
# envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
# python -m benchmarks.train --algo sac -conf benchmarks/hyperparams/sac_goal.yml
# The same networks, batch size and warm-up as RFPG; the rest (entropy tuning included) are Stable-Baselines3's
# defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
ContinuousFrozenLake-v0:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random
    reward: goal_distance

ContinuousFrozenLake8x8-v0:
  n_timesteps: 40000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random
    reward: goal_distance
