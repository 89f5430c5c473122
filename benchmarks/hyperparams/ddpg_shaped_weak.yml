# DDPG with a shaped reward: eq. 1 with weights b = 0.01/n (a hundredth of the default 1/n), norm 2: at most 0.014 per step, so the penalty of a whole episode stays near a hole's -1.
# One of the reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards), in the RL Zoo's format:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_shaped_weak.yml
# Only the training env is shaped: evaluation keeps the sparse reward r = w.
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
    reward: shaped
    reward_weights: [0.0025, 0.0025]
    reward_norm: 2.0
