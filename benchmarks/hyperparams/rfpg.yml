# RFPG on the continuous FrozenLake, in the RL Zoo's format: python -m benchmarks.train --algo rfpg -conf benchmarks/hyperparams/rfpg.yml
# Everything not listed is RFPG's own default (sb3_rfpg.RFPG), so that tuning the defaults needs no change here.
# batch_size and learning_starts are the protocol every algorithm of the benchmark shares.
# Training starts from a random frozen cell (Algorithm 1); the suite evaluates from the fixed start with
# --eval-env-kwargs start:"'fixed'".
ContinuousFrozenLake-v0:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random

ContinuousFrozenLake8x8-v0:
  n_timesteps: 40000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random

# Gymnasium's own tasks made reward-free (envs/reward_free.py): RFPG's defaults with the suite's networks and batch size
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"

# Plain epsilon-greedy (random_action_repeat 1): a push held for tens of steps drops the pole, so with held random
# actions the training episodes end long before the cart can drift off the track, and G never learns that failure
# (docs/algorithm.md, "Survival tasks"). The deterministic policy is A-target, the Polyak average of A: A itself
# balances the pole at one evaluation and lets the cart drift off the track at the next. [256, 256], as DDPG and SAC
RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  random_action_repeat: 1
  predict_with_target: True
  policy_kwargs: "dict(net_arch=[256, 256])"

# learning_starts as the zoo's DDPG and TD3 on LunarLanderContinuous-v3. A survival task until it lands, as CartPole:
# plain epsilon-greedy and A-target deployed. P predicts each coordinate's change in units of its standard deviation
# (standardize_deltas): in the half-widths of the observation space a leg's contact flag changes by 2 where a frame's
# velocity changes by 0.002, and eq. 7 learns the contacts and not the flight (docs/algorithm.md, "Standardised changes")
RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 10000
  random_action_repeat: 1
  predict_with_target: True
  policy_kwargs: "dict(net_arch=[64, 64], standardize_deltas=True)"
