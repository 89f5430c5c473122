# DDPG on the continuous FrozenLake with the sparse reward r = w, in the RL Zoo's format:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg.yml
# The same networks, batch size and warm-up as RFPG; the rest are Stable-Baselines3's defaults.
# Training starts from a random frozen cell, as RFPG's; the suite evaluates from the fixed start.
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

# Gymnasium's own tasks (envs/reward_free.py): DDPG trains on the env's own reward, with Gaussian action noise
# (std 0.1, the zoo's usual choice) and the suite's networks, batch size and warm-up.
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

# [256, 256] on CartPole, as RFPG and SAC there (SAC's default size)
RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"

# The zoo's LunarLanderContinuous-v3 settings (rl_zoo3/hyperparams/ddpg.yml), with the suite's smaller networks
RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'
  gamma: 0.98
  buffer_size: 200000
  learning_starts: 10000
  noise_type: 'normal'
  noise_std: 0.1
  batch_size: 256
  policy_kwargs: "dict(net_arch=[64, 64])"
