# TQC (sb3-contrib) on Gymnasium's own tasks (envs/reward_free.py), trained on the env's own reward:
# python -m benchmarks.train --algo tqc --env RewardFreeLunarLanderContinuous-v3 -conf benchmarks/hyperparams/tqc_env.yml

# The zoo's LunarLanderContinuous-v3 settings (rl_zoo3/hyperparams/tqc.yml), in the lunar suite's budget of 100k steps
# (the zoo's is 5e5; its learning rate decays linearly to 0 over the run's steps)
RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'
  learning_rate: lin_7.3e-4
  buffer_size: 1000000
  batch_size: 256
  ent_coef: 'auto'
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[400, 300])"
