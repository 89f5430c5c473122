# SAC on the continuous FrozenLake with the sparse reward r = w, in the RL Zoo's format:
# python -m benchmarks.train --algo sac -conf benchmarks/hyperparams/sac.yml
# The same networks, batch size and warm-up as RFPG; the rest (entropy tuning included) are Stable-Baselines3's defaults.
# Training starts from a random frozen cell, as RFPG's; the suite evaluates from the fixed start.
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

# Variants of these settings, each a section of entries keyed by env id as above: another reward design, another
# exploration or another family of tasks. benchmarks.train runs one with --variant NAME, and each entry of the
# suites (benchmarks/suite/registry.py) names the variant it trains with.
variants:

  # SAC on Gymnasium's own tasks (envs/reward_free.py), trained on the env's own reward:
  # python -m benchmarks.train --algo sac --env RewardFreeCartPoleContinuous-v1 --variant env
  # The zoo's tuned settings where it has them (rl_zoo3/hyperparams/sac.yml), the suite's protocol where it has none.
  env:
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

  # SAC with the reward a practitioner writes for the lake, r = 10 w - d / n per step (the design of ddpg.yml's `goal` variant;
  # envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
  # python -m benchmarks.train --algo sac --variant goal
  # The same networks, batch size and warm-up as RFPG; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  goal:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: goal_distance

    ContinuousFrozenLake8x8-v0:
      n_timesteps: 40000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: goal_distance

  # SAC with the goal-distance reward and a weaker terminal weight, r = 3 w - d / n per step (the design of
  # ddpg.yml's `goal_w3` variant).
  # One of SAC's reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards_sac), in the RL
  # Zoo's format: python -m benchmarks.train --algo sac --variant goal_w3
  # The networks, batch size and warm-up of sac.yml; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  goal_w3:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: goal_distance
        terminal_weight: 3.0

  # SAC with hindsight experience replay (SB3's HerReplayBuffer, the 'future' strategy with 4 sampled goals, as the
  # zoo's FetchReach configs) on the goal-conditioned lakes (envs/goal_lake.py), sparse reward r = w for the desired goal:
  # python -m benchmarks.train --algo sac --env ContinuousFrozenLakeGoal-v0 --variant her
  # The suite's networks, batch size and warm-up; the rest are the library's defaults. Training draws random starts and
  # the map's goal; the suite evaluates from the fixed start to the goal G, as every other row.
  her:
    ContinuousFrozenLakeGoal-v0:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random

    ContinuousFrozenLakeGoal8x8-v0:
      n_timesteps: 40000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random

  # SAC with hindsight experience replay as the `her` variant, on the goal-conditioned lakes whose episodes go on in the
  # goal cell (terminate_at_goal: false, +1 per step there; holes and the time limit still end them), as Gymnasium-Robotics'
  # goal tasks do. SB3's HerReplayBuffer keeps the stored done of a relabelled transition, so only with this variant do
  # relabelled goals and the desired one agree on what reaching a goal is worth (envs/goal_lake.py):
  # python -m benchmarks.train --algo sac --env ContinuousFrozenLakeGoal-v0 --variant her_continuing
  # The suite evaluates from the fixed start on the lake's task, the episode ending at the goal G, as every other row.
  her_continuing:
    ContinuousFrozenLakeGoal-v0:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        terminate_at_goal: false

    ContinuousFrozenLakeGoal8x8-v0:
      n_timesteps: 40000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        terminate_at_goal: false

  # SAC + HER on the goal-conditioned tasks, with the RL Zoo's FetchReach settings (rl_zoo3's sac.yml, FetchReach-v1:
  # 20k steps, [64, 64], gamma 0.95, lr 1e-3, batch 256, 1,000 warm-up steps, normalize, the 'future' strategy with
  # 4 sampled goals) for every task, the zoo having none for the others:
  # python -m benchmarks.train --algo sac --env FetchReach-v4 --variant her_goals
  her_goals:
    FetchReach-v4: &her-goals-zoo-fetch-reach
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      buffer_size: 1000000
      ent_coef: 'auto'
      batch_size: 256
      gamma: 0.95
      learning_rate: 0.001
      learning_starts: 1000
      normalize: True
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"

    # FetchPush: the zoo's FetchPush settings (rl_zoo3's tqc.yml, FetchPush-v1: gamma 0.95, lr 1e-3, tau 0.05, the
    # 'future' strategy with 4 sampled goals) with the suite's budget and networks: 50k steps instead of 1e6, [256, 256]
    # and batch 256 instead of [512, 512, 512] and 2048
    FetchPush-v4:
      <<: *her-goals-zoo-fetch-reach
      n_timesteps: 50000
      tau: 0.05
      policy_kwargs: "dict(net_arch=[256, 256])"

    # The goal lake with a new random goal (a frozen cell) in every episode; holes end the episode (the reward is -1 there)
    ContinuousFrozenLakeGoal-v0:
      <<: *her-goals-zoo-fetch-reach
      normalize: False
      env_kwargs:
        start: random

    # PointMaze, which the zoo has no config for: the settings a user of SB3's HER picks for a maze whose goal is tens of
    # steps away (gamma 0.99, [256, 256]); PointMaze reports info["success"], which IsSuccessInfoWrapper names is_success
    PointMaze_UMaze-v3: &her-goals-point-maze
      <<: *her-goals-zoo-fetch-reach
      n_timesteps: 30000
      gamma: 0.99
      learning_rate: 0.0003
      policy_kwargs: "dict(net_arch=[256, 256])"
      env_wrapper: benchmarks.goal_envs.IsSuccessInfoWrapper

    PointMaze_Medium-v3:
      <<: *her-goals-point-maze
      n_timesteps: 100000

    # The goal lake on the 8x8 map, goals up to about 50 steps away: the suite's PointMaze settings (gamma 0.99, lr 3e-4,
    # [256, 256]) on the lake's own observations, as on the 4x4 lake
    ContinuousFrozenLakeGoal8x8-v0:
      <<: *her-goals-zoo-fetch-reach
      n_timesteps: 50000
      normalize: False
      gamma: 0.99
      learning_rate: 0.0003
      policy_kwargs: "dict(net_arch=[256, 256])"
      env_kwargs:
        start: random

  # SAC with potential-based shaping, r = 10 w + 0.99 Phi(s') - Phi(s), Phi = -(the geodesic distance to the
  # goal around the holes) / n (the design of ddpg.yml's `potential` variant; 0.99 is SAC's own discount, so the optimum is kept).
  # One of SAC's reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards_sac), in the RL
  # Zoo's format: python -m benchmarks.train --algo sac --variant potential
  # The networks, batch size and warm-up of sac.yml; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  potential:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: potential

  # SAC with the shaped reward of eq. 1 (r = w - ||b (s - s_g)||_m, b = 1/n, m = 2; the design of ddpg.yml's `shaped` variant).
  # One of SAC's reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards_sac), in the RL
  # Zoo's format: python -m benchmarks.train --algo sac --variant shaped
  # The networks, batch size and warm-up of sac.yml; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  shaped:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: shaped

  # SAC with eq. 1's shaped reward with weights b = 0.01/n and the L1 norm (the design of ddpg.yml's `shaped_l1` variant).
  # One of SAC's reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards_sac), in the RL
  # Zoo's format: python -m benchmarks.train --algo sac --variant shaped_l1
  # The networks, batch size and warm-up of sac.yml; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  shaped_l1:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: shaped
        reward_weights: [0.0025, 0.0025]
        reward_norm: 1.0

  # SAC with eq. 1's shaped reward with weights b = 0.01/n and norm 2 (the design of ddpg.yml's `shaped_weak` variant).
  # One of SAC's reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards_sac), in the RL
  # Zoo's format: python -m benchmarks.train --algo sac --variant shaped_weak
  # The networks, batch size and warm-up of sac.yml; the rest (entropy tuning included) are Stable-Baselines3's
  # defaults. Only the training env is shaped: evaluation keeps the sparse reward r = w.
  shaped_weak:
    ContinuousFrozenLake-v0:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        reward: shaped
        reward_weights: [0.0025, 0.0025]
        reward_norm: 2.0
