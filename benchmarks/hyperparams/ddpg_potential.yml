# DDPG with potential-based shaping (Ng, Harada and Russell, 1999), r = 10 w + 0.99 Phi(s') - Phi(s) with Phi = -(the
# geodesic distance to the goal around the holes) / n (envs/continuous_frozen_lake.py, reward="potential"), in the RL
# Zoo's format: python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg_potential.yml
# potential_gamma is DDPG's own discount (SB3's default, 0.99), so the shaping leaves the optimal policy unchanged.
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
    reward: potential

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
    reward: potential
