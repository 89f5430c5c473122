# RFPG on the goal-conditioned tasks (Dict observations; relabelled goals, GoalStateQuantityReplayBuffer's defaults:
# the 'future' strategy with 1 sampled goal per real one): python -m benchmarks.train --algo rfpg --env FetchReach-v4 \
#     -conf benchmarks/hyperparams/rfpg_goals.yml
# The protocol of the zoo's FetchReach configs for SAC and TQC + HER (20k steps, [64, 64], gamma 0.95, batch 256,
# 1,000 warm-up steps, normalize, one gradient step per env step: train_freq 1, where RFPG's default trains every
# second step); plain epsilon-greedy (random_action_repeat 1): a held random action carries the arm away from goals
# that are a few steps off; the one-step value target of eq. 5 (horizon 1): the arm has no failure state for an
# imagined rollout to see, and each imagined step costs a pass of A-target and P (docs/goals.md, "Imagined horizon");
# the normalised observation itself as the networks' features (n_frequencies 0): under VecNormalize the Fourier
# features' octaves are set by the clip bounds, not by where the observations lie, and the arm's values have no edge for
# them to draw (docs/goals.md, "Features"). The rest are RFPG's own defaults. w is +1 within Fetch's own 5 cm of the
# goal (GoalStateQuantityWrapper).
FetchReach-v4:
  n_timesteps: 20000
  policy: 'MultiInputPolicy'
  train_freq: 1
  horizon: 1
  batch_size: 256
  learning_starts: 1000
  gamma: 0.95
  random_action_repeat: 1
  normalize: True
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(n_frequencies=0))"
  env_wrapper: sb3_rfpg.GoalStateQuantityWrapper

# FetchPush: the block must be pushed to the goal, and the arm must find the block first. FetchReach's settings with the
# suite's [256, 256] networks (the zoo trains TQC + HER 1e6 steps with [512, 512, 512] and batch 2048; the suite
# affords 50k steps). w is +1 when the block is within Fetch's own 5 cm of the goal
FetchPush-v4:
  n_timesteps: 50000
  policy: 'MultiInputPolicy'
  train_freq: 1
  horizon: 1
  batch_size: 256
  learning_starts: 1000
  gamma: 0.95
  random_action_repeat: 1
  normalize: True
  policy_kwargs: "dict(net_arch=[256, 256], features_extractor_kwargs=dict(n_frequencies=0))"
  env_wrapper: sb3_rfpg.GoalStateQuantityWrapper

# The goal lake reports w itself (+1 in the goal's cell, -1 in a hole) and has compute_state_quantity
ContinuousFrozenLakeGoal-v0:
  n_timesteps: 20000
  policy: 'MultiInputPolicy'
  batch_size: 256
  learning_starts: 1000
  gamma: 0.95
  random_action_repeat: 1
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    start: random

# PointMaze (Gymnasium-Robotics): a new start and goal cell in every episode; the suite's tasks end the episode at the
# goal (continuing_task=False) and w is +1 within the env's own success radius, 0.45. The zoo has no PointMaze config:
# RFPG's defaults (gamma 0.99, held random actions) with normalize and the normalised observation itself as the
# networks' features, as on Fetch, and the [256, 256] networks of the suite's SAC and TQC + HER on PointMaze
PointMaze_Medium-v3: &point-maze
  n_timesteps: 100000
  policy: 'MultiInputPolicy'
  normalize: True
  policy_kwargs: "dict(net_arch=[256, 256], features_extractor_kwargs=dict(n_frequencies=0))"
  env_wrapper:
    - sb3_rfpg.GoalStateQuantityWrapper:
        distance_threshold: 0.45

# On UMaze a goal in the other arm lies behind the inner wall, and the ball must first move away from it: A follows
# eq. 4 over 5 imagined steps (actor_horizon 5), so that a step into the detour is ranked by where it leads
# (docs/goals.md, "Looking further ahead on UMaze")
PointMaze_UMaze-v3:
  <<: *point-maze
  n_timesteps: 30000
  actor_horizon: 5
