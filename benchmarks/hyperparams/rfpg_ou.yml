# RFPG with the exploration of the RL Zoo's tuned MountainCarContinuous-v0 config for DDPG and TD3: Ornstein-Uhlenbeck
# action noise with sigma 0.5 (on top of RFPG's epsilon-greedy) and the discount SB3 uses there (0.99, RFPG's default
# too). The networks, batch size and warm-up are the suite's. RFPG's defaults reach the flag without it (the gym suite).
# python -m benchmarks.train --algo rfpg -conf benchmarks/hyperparams/rfpg_ou.yml --env RewardFreeMountainCarContinuous-v0
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  gamma: 0.99
  noise_type: 'ornstein-uhlenbeck'
  noise_std: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"

RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  gamma: 0.99
  noise_type: 'ornstein-uhlenbeck'
  noise_std: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"
