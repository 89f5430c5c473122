# DDPG with the shaped reward of eq. 1 (r = w - ||b (s - s_g)||_m), in the RL Zoo's format. The zoo keys
# hyperparameters by env id, so this variant is a file of its own:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_shaped.yml
# Only the training env is shaped: evaluation (--eval-env-kwargs start:"'fixed'") keeps the sparse reward r = w,
# so that its returns compare with every other algorithm's.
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
    reward: shaped
