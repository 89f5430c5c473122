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

# RFPG's defaults: with no target to reach, the deterministic policy is A-target, the Polyak average of A
# (predict_with_target=None); A itself balances the pole at one evaluation and lets the cart drift off the track at the
# next (docs/algorithm.md, "Survival tasks")
RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  policy_kwargs: "dict(net_arch=[64, 64])"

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

# Variants of these settings, each a section of entries keyed by env id as above: another reward design, another
# exploration or another family of tasks. benchmarks.train runs one with --variant NAME, and each entry of the
# suites (benchmarks/suite/registry.py) names the variant it trains with.
variants:

  # RFPG with its defaults on every task of the suites: python -m benchmarks.suite --suite defaults_fetch_reach
  # Each entry holds what the task itself fixes and nothing that tunes RFPG: the training length, the policy for the
  # observation space, the env's own kwargs (training from random starts on the lakes) and, where the env reports no
  # state quantity itself, the wrapper that says what w is (a target within the env's own success distance).
  defaults:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      env_kwargs:
        start: random

    ContinuousFrozenLake8x8-v0:
      n_timesteps: 40000
      policy: 'MlpPolicy'
      env_kwargs:
        start: random

    RewardFreeMountainCarContinuous-v0:
      n_timesteps: 50000
      policy: 'MlpPolicy'

    RewardFreeCartPoleContinuous-v1:
      n_timesteps: 20000
      policy: 'MlpPolicy'

    RewardFreeLunarLanderContinuous-v3:
      n_timesteps: 100000
      policy: 'MlpPolicy'

    FetchReach-v4:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      env_wrapper: sb3_rfpg.GoalStateQuantityWrapper

    ContinuousFrozenLakeGoal-v0:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      env_kwargs:
        start: random

    ContinuousFrozenLakeGoal8x8-v0:
      n_timesteps: 50000
      policy: 'MultiInputPolicy'
      env_kwargs:
        start: random

    PointMaze_Medium-v3: &defaults-point-maze
      n_timesteps: 100000
      policy: 'MultiInputPolicy'
      env_wrapper:
        - sb3_rfpg.GoalStateQuantityWrapper:
            distance_threshold: 0.45

    PointMaze_UMaze-v3:
      <<: *defaults-point-maze
      n_timesteps: 30000

  # RFPG on the goal-conditioned tasks (Dict observations; relabelled goals, GoalStateQuantityReplayBuffer's defaults:
  # the 'future' strategy with 1 sampled goal per real one): python -m benchmarks.train --algo rfpg --env FetchReach-v4 \
  #     --variant goals
  # The protocol of the zoo's FetchReach configs for SAC and TQC + HER (20k steps, [64, 64], gamma 0.95, batch 256,
  # 1,000 warm-up steps, normalize, one gradient step per env step: train_freq 1, where RFPG's default trains every
  # second step); plain epsilon-greedy (random_action_repeat 1): a held random action carries the arm away from goals
  # that are a few steps off; the one-step value target of eq. 5 (horizon 1): the arm has no failure state for an
  # imagined rollout to see, and each imagined step costs a pass of A-target and P (docs/goals.md, "Imagined horizon");
  # the normalised observation itself as the networks' features (n_frequencies 0): under VecNormalize the Fourier
  # features' octaves are set by the clip bounds, not by where the observations lie, and the arm's values have no edge for
  # them to draw (docs/goals.md, "Features"). The rest are RFPG's own defaults. w is +1 within Fetch's own 5 cm of the
  # goal (GoalStateQuantityWrapper).
  goals:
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
    # RFPG's own gamma and holds of random actions with normalize and the normalised observation itself as the
    # networks' features, as on Fetch, and the [256, 256] networks of the suite's SAC and TQC + HER on PointMaze (the
    # committed rows ran with gamma 0.99 and holds of up to 100 steps, the defaults before they came from the time limit)
    PointMaze_Medium-v3: &goals-point-maze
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
      <<: *goals-point-maze
      n_timesteps: 30000
      actor_horizon: 5

  # RFPG with the exploration of the RL Zoo's tuned MountainCarContinuous-v0 config for DDPG and TD3: Ornstein-Uhlenbeck
  # action noise with sigma 0.5 (on top of RFPG's epsilon-greedy) and the discount SB3 uses there (0.99, RFPG's default
  # too). The networks, batch size and warm-up are the suite's. RFPG's defaults reach the flag without it (the gym suite).
  # python -m benchmarks.train --algo rfpg --variant ou --env RewardFreeMountainCarContinuous-v0
  ou:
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

  # Algorithm 1 as the paper writes it (sb3_rfpg.paper_hyperparams), on the suite's protocol (batch size, warm-up,
  # networks) as rfpg.yml, with the paper's own readings where RFPG's are fixed (outcome_bound, residual_noise,
  # explore_until_outcome: benchmarks/readings.py): python -m benchmarks.train --algo rfpg_ablation -conf benchmarks/hyperparams/rfpg.yml --variant paper
  # One-step value targets, gamma 0.9, one value network of the observation alone, plain epsilon-greedy from the first step,
  # every network updated at every env step, eq. 4 alone as the actor loss.
  paper:
    ContinuousFrozenLake-v0: &paper-lake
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
      <<: *paper-lake
      n_timesteps: 40000
