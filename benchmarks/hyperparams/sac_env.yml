# SAC on Gymnasium's own tasks (envs/reward_free.py), trained on the env's own reward:
# python -m benchmarks.train --algo sac --env RewardFreeCartPoleContinuous-v1 -conf benchmarks/hyperparams/sac_env.yml
# The zoo's tuned settings where it has them (rl_zoo3/hyperparams/sac.yml), the suite's protocol where it has none.

# The zoo's MountainCarContinuous-v0 settings: gSDE with a small initial std, gamma 0.9999, 32 gradient steps every
# 32 env steps
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  learning_rate: !!float 3e-4
  buffer_size: 50000
  batch_size: 512
  ent_coef: 0.1
  train_freq: 32
  gradient_steps: 32
  gamma: 0.9999
  tau: 0.01
  learning_starts: 0
  use_sde: True
  policy_kwargs: "dict(log_std_init=-3.67, net_arch=[64, 64], use_expln=True)"

# The zoo has no continuous CartPole: Stable-Baselines3's defaults (entropy tuning and its [256, 256] networks
# included) with the suite's batch size and warm-up; the reward is the env's +1 per step
RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[256, 256])"

# The zoo's LunarLanderContinuous-v3 settings, in the lunar suite's budget of 100k steps (the zoo's is 5e5; its learning
# rate decays linearly to 0 over the run's steps)
RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_rate: lin_7.3e-4
  buffer_size: 1000000
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[400, 300])"
