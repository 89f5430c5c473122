# DDPG on the continuous FrozenLake with the sparse reward r = w, in the RL Zoo's format:
# python -m benchmarks.train --algo ddpg -conf benchmarks/hyperparams/ddpg.yml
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

# Gymnasium's own tasks (envs/reward_free.py): DDPG trains on the env's own reward, with Gaussian action noise
# (std 0.1, the zoo's usual choice) and the suite's networks, batch size and warm-up.
RewardFreeMountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

# [256, 256] on CartPole, as RFPG and SAC there (SAC's default size)
RewardFreeCartPoleContinuous-v1:
  n_timesteps: 20000
  policy: 'MlpPolicy'
  batch_size: 256
  learning_starts: 1000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"

# The zoo's LunarLanderContinuous-v3 settings (rl_zoo3/hyperparams/ddpg.yml), with the suite's smaller networks
RewardFreeLunarLanderContinuous-v3:
  n_timesteps: 100000
  policy: 'MlpPolicy'
  gamma: 0.98
  buffer_size: 200000
  learning_starts: 10000
  noise_type: 'normal'
  noise_std: 0.1
  batch_size: 256
  policy_kwargs: "dict(net_arch=[64, 64])"

# Variants of these settings, each a section of entries keyed by env id as above: another reward design, another
# exploration or another family of tasks. benchmarks.train runs one with --variant NAME, and each entry of the
# suites (benchmarks/suite/registry.py) names the variant it trains with.
variants:

  # DDPG with the reward a practitioner writes for the lake, r = 10 w - d / n per step (d: the distance to the centre
  # of the goal cell; envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
  # python -m benchmarks.train --algo ddpg --variant goal
  # The goal is worth more than any walk costs, and a hole costs more than the walk it saves (unlike eq. 1 with a
  # terminal +-1, the `shaped` variant). Only the training env is shaped: evaluation keeps the sparse reward r = w.
  goal:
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
        reward: goal_distance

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
        reward: goal_distance

  # DDPG with the goal-distance reward and a weaker terminal weight, r = 3 w - d / n per step (d: the distance to the centre
  # of the goal cell; envs/continuous_frozen_lake.py, reward="goal_distance"), in the RL Zoo's format:
  # python -m benchmarks.train --algo ddpg --variant goal_w3 (claim (2): one more reward design)
  # With c = 3 a long walk costs about as much as the goal is worth: a choice a practitioner could also make, and how
  # far DDPG's result moves with it is claim (2)'s question. Only the training env is shaped: evaluation keeps r = w.
  goal_w3:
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
        reward: goal_distance
        terminal_weight: 3.0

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
        reward: goal_distance
        terminal_weight: 3.0

  # DDPG with hindsight experience replay (SB3's HerReplayBuffer, the 'future' strategy with 4 sampled goals, as the
  # zoo's FetchReach configs) on the goal-conditioned lakes (envs/goal_lake.py), sparse reward r = w for the desired goal:
  # python -m benchmarks.train --algo ddpg --env ContinuousFrozenLakeGoal-v0 --variant her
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

  # DDPG with hindsight experience replay as the `her` variant, on the goal-conditioned lakes whose episodes go on in the
  # goal cell (terminate_at_goal: false, +1 per step there; holes and the time limit still end them), as Gymnasium-Robotics'
  # goal tasks do. SB3's HerReplayBuffer keeps the stored done of a relabelled transition, so only with this variant do
  # relabelled goals and the desired one agree on what reaching a goal is worth (envs/goal_lake.py):
  # python -m benchmarks.train --algo ddpg --env ContinuousFrozenLakeGoal-v0 --variant her_continuing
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

  # DDPG with the exploration noise of the RL Zoo's tuned MountainCarContinuous-v0 config (rl_zoo3/hyperparams/ddpg.yml):
  # Ornstein-Uhlenbeck noise with sigma 0.5. The networks, batch size and warm-up are the suite's ([64, 64], 256, 1000);
  # the zoo's own config uses net_arch [400, 300] and 300,000 steps.
  # python -m benchmarks.train --algo ddpg --variant ou --env RewardFreeMountainCarContinuous-v0
  ou:
    RewardFreeMountainCarContinuous-v0:
      n_timesteps: 50000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      noise_type: 'ornstein-uhlenbeck'
      noise_std: 0.5
      policy_kwargs: "dict(net_arch=[64, 64])"

    RewardFreeCartPoleContinuous-v1:
      n_timesteps: 20000
      policy: 'MlpPolicy'
      batch_size: 256
      learning_starts: 1000
      noise_type: 'ornstein-uhlenbeck'
      noise_std: 0.5
      policy_kwargs: "dict(net_arch=[64, 64])"

  # DDPG with potential-based shaping (Ng, Harada and Russell, 1999), r = 10 w + 0.99 Phi(s') - Phi(s) with Phi = -(the
  # geodesic distance to the goal around the holes) / n (envs/continuous_frozen_lake.py, reward="potential"), in the RL
  # Zoo's format: python -m benchmarks.train --algo ddpg --variant potential
  # potential_gamma is DDPG's own discount (SB3's default, 0.99), so the shaping leaves the optimal policy unchanged.
  # Only the training env is shaped: evaluation keeps the sparse reward r = w.
  potential:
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

  # DDPG with the shaped reward of eq. 1 (r = w - ||b (s - s_g)||_m):
  # python -m benchmarks.train --algo ddpg --variant shaped
  # Only the training env is shaped: evaluation (--eval-env-kwargs start:"'fixed'") keeps the sparse reward r = w,
  # so that its returns compare with every other algorithm's.
  shaped:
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
        reward: shaped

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
        reward: shaped

  # DDPG with a shaped reward: eq. 1 with weights b = 0.01/n and the L1 norm (m = 1).
  # One of the reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards), in the RL Zoo's format:
  # python -m benchmarks.train --algo ddpg --variant shaped_l1
  # Only the training env is shaped: evaluation keeps the sparse reward r = w.
  shaped_l1:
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
        reward: shaped
        reward_weights: [0.0025, 0.0025]
        reward_norm: 1.0

  # DDPG with a shaped reward: eq. 1 with weights b = 0.01/n (a hundredth of the default 1/n), norm 2: at most 0.014 per step, so the penalty of a whole episode stays near a hole's -1.
  # One of the reward designs of the claim-(2) suite (python -m benchmarks.suite --suite rewards), in the RL Zoo's format:
  # python -m benchmarks.train --algo ddpg --variant shaped_weak
  # Only the training env is shaped: evaluation keeps the sparse reward r = w.
  shaped_weak:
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
        reward: shaped
        reward_weights: [0.0025, 0.0025]
        reward_norm: 2.0
