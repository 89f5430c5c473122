# TQC (sb3-contrib) on the continuous FrozenLake with the sparse reward r = w, in the RL Zoo's format:
# python -m benchmarks.train --algo tqc --env ContinuousFrozenLake-v0 -conf benchmarks/hyperparams/tqc.yml
# The suite's networks, batch size and warm-up; the rest are sb3-contrib's defaults.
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

  # TQC (sb3-contrib) on Gymnasium's own tasks (envs/reward_free.py), trained on the env's own reward:
  # python -m benchmarks.train --algo tqc --env RewardFreeLunarLanderContinuous-v3 --variant env
  env:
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

  # TQC (sb3-contrib) with hindsight experience replay (SB3's HerReplayBuffer, the 'future' strategy with 4 sampled goals, as the
  # zoo's FetchReach configs) on the goal-conditioned lakes (envs/goal_lake.py), sparse reward r = w for the desired goal:
  # python -m benchmarks.train --algo tqc --env ContinuousFrozenLakeGoal-v0 --variant her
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

  # TQC (sb3-contrib) with hindsight experience replay as the `her` variant, on the goal-conditioned lakes whose episodes go on in the
  # goal cell (terminate_at_goal: false, +1 per step there; holes and the time limit still end them), as Gymnasium-Robotics'
  # goal tasks do. SB3's HerReplayBuffer keeps the stored done of a relabelled transition, so only with this variant do
  # relabelled goals and the desired one agree on what reaching a goal is worth (envs/goal_lake.py):
  # python -m benchmarks.train --algo tqc --env ContinuousFrozenLakeGoal-v0 --variant her_continuing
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

  # TQC + HER on the goal-conditioned tasks, with the RL Zoo's FetchReach settings (rl_zoo3's tqc.yml, FetchReach-v1:
  # 20k steps, [64, 64], one critic, gamma 0.95, lr 1e-3, batch 256, 1,000 warm-up steps, normalize, the 'future'
  # strategy with 4 sampled goals) for every task, the zoo having none for the others:
  # python -m benchmarks.train --algo tqc --env FetchReach-v4 --variant her_goals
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
      policy_kwargs: "dict(net_arch=[64, 64], n_critics=1)"

    # FetchPush: the zoo's FetchPush settings (rl_zoo3's tqc.yml, FetchPush-v1: gamma 0.95, lr 1e-3, tau 0.05, the
    # 'future' strategy with 4 sampled goals) with the suite's budget and networks: 50k steps instead of 1e6, [256, 256]
    # and batch 256 instead of [512, 512, 512] and 2048
    FetchPush-v4:
      <<: *her-goals-zoo-fetch-reach
      n_timesteps: 50000
      tau: 0.05
      policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"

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
      policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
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
      policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
      env_kwargs:
        start: random
