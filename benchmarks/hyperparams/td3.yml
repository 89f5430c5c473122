# TD3 on the continuous FrozenLake with the sparse reward r = w, in the RL Zoo's format:
# python -m benchmarks.train --algo td3 -conf benchmarks/hyperparams/td3.yml
# The same networks, batch size and warm-up as RFPG; the rest are Stable-Baselines3's defaults.
# Training starts from a random frozen cell, as RFPG's; the suite evaluates from the fixed start.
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

# Variants of these settings, each a section of entries keyed by env id as above: another reward design, another
# exploration or another family of tasks. benchmarks.train runs one with --variant NAME, and each entry of the
# suites (benchmarks/suite/registry.py) names the variant it trains with.
variants:

  # TD3 with hindsight experience replay (SB3's HerReplayBuffer, the 'future' strategy with 4 sampled goals, as the
  # zoo's FetchReach configs) on the goal-conditioned lakes (envs/goal_lake.py), sparse reward r = w for the desired goal:
  # python -m benchmarks.train --algo td3 --env ContinuousFrozenLakeGoal-v0 --variant her
  # The suite's networks, batch size and warm-up; the rest are the library's defaults. Training draws random starts and
  # the map's goal; the suite evaluates from the fixed start to the goal G, as every other row.
  her:
    ContinuousFrozenLakeGoal-v0:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      noise_type: 'normal'
      noise_std: 0.1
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
      noise_type: 'normal'
      noise_std: 0.1
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random

  # TD3 with hindsight experience replay as the `her` variant, on the goal-conditioned lakes whose episodes go on in the
  # goal cell (terminate_at_goal: false, +1 per step there; holes and the time limit still end them), as Gymnasium-Robotics'
  # goal tasks do. SB3's HerReplayBuffer keeps the stored done of a relabelled transition, so only with this variant do
  # relabelled goals and the desired one agree on what reaching a goal is worth (envs/goal_lake.py):
  # python -m benchmarks.train --algo td3 --env ContinuousFrozenLakeGoal-v0 --variant her_continuing
  # The suite evaluates from the fixed start on the lake's task, the episode ending at the goal G, as every other row.
  her_continuing:
    ContinuousFrozenLakeGoal-v0:
      n_timesteps: 20000
      policy: 'MultiInputPolicy'
      batch_size: 256
      learning_starts: 1000
      noise_type: 'normal'
      noise_std: 0.1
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
      noise_type: 'normal'
      noise_std: 0.1
      replay_buffer_class: HerReplayBuffer
      replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
      policy_kwargs: "dict(net_arch=[64, 64])"
      env_kwargs:
        start: random
        terminate_at_goal: false
