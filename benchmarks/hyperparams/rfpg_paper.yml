# Algorithm 1 as the paper writes it (sb3_rfpg.paper_hyperparams), on the suite's protocol (batch size, warm-up,
# networks) as rfpg.yml, with the paper's own readings where RFPG's are fixed (outcome_bound, residual_noise,
# explore_until_outcome: benchmarks/readings.py): python -m benchmarks.train --algo rfpg_ablation -conf benchmarks/hyperparams/rfpg_paper.yml
# One-step value targets, gamma 0.9, one value network of the observation alone, plain epsilon-greedy from the first step,
# every network updated at every env step, eq. 4 alone as the actor loss.
ContinuousFrozenLake-v0: &paper
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  gamma: 0.9
  train_freq: 1
  policy_delay: 1
  horizon: 1
  target_batch_size: 0
  n_action_samples: 0
  random_action_repeat: 1
  target_policy_noise: 0.0
  outcome_bound: False
  residual_noise: False
  explore_until_outcome: False
  policy_kwargs: "dict(net_arch=[64, 64], n_values=1, features_extractor_kwargs=dict(n_frequencies=0))"
  env_kwargs:
    start: random

ContinuousFrozenLake8x8-v0:
  <<: *paper
  n_timesteps: 40000
