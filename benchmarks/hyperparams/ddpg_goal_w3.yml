# DDPG with the goal-distance reward and a weaker terminal weight, r = 3 w - d / n per step (d: the distance to the centre
# of the goal cell; envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_goal_w3.yml (claim (2): one more reward design)
# With c = 3 a long walk costs about as much as the goal is worth: a choice a practitioner could also make, and how
# far DDPG's result moves with it is claim (2)'s question. Only the training env is shaped: evaluation keeps r = w.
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
    terminal_weight: 3.0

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
    terminal_weight: 3.0
