# DDPG with the exploration noise of the RL Zoo's tuned MountainCarContinuous-v0 config (rl_zoo3/hyperparams/ddpg.yml):
# Ornstein-Uhlenbeck noise with sigma 0.5. The networks, batch size and warm-up are the suite's ([64, 64], 256, 1000);
# the zoo's own config uses net_arch [400, 300] and 300,000 steps.
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_ou.yml --env RewardFreeMountainCarContinuous-v0
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'ornstein-uhlenbeck'
  noise_std: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"

RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'ornstein-uhlenbeck'
  noise_std: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"
