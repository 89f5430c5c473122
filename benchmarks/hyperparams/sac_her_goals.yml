# SAC + HER on the goal-conditioned tasks, with the RL Zoo's FetchReach settings (rl_zoo3's sac.yml, FetchReach-v1:
# 20k steps, [64, 64], gamma 0.95, lr 1e-3, batch 256, 1,000 warm-up steps, normalize, the 'future' strategy with
# 4 sampled goals) for every task, the zoo having none for the others:
# python -m benchmarks.train --algo sac --env FetchReach-v4 -conf benchmarks/hyperparams/sac_her_goals.yml
FetchReach-v4: &zoo-fetch-reach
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
  <<: *zoo-fetch-reach
  n_timesteps: 50000
  tau: 0.05
  policy_kwargs: "dict(net_arch=[256, 256])"

# The goal lake with a new random goal (a frozen cell) in every episode; holes end the episode (the reward is -1 there)
ContinuousFrozenLakeGoal-v0:
  <<: *zoo-fetch-reach
  normalize: False
  env_kwargs:
    start: random

# PointMaze, which the zoo has no config for: the settings a user of SB3's HER picks for a maze whose goal is tens of
# steps away (gamma 0.99, [256, 256]); PointMaze reports info["success"], which IsSuccessInfoWrapper names is_success
PointMaze_UMaze-v3: &point-maze
  <<: *zoo-fetch-reach
  n_timesteps: 30000
  gamma: 0.99
  learning_rate: 0.0003
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_wrapper: benchmarks.goal_envs.IsSuccessInfoWrapper

PointMaze_Medium-v3:
  <<: *point-maze
  n_timesteps: 100000

# The goal lake on the 8x8 map, goals up to about 50 steps away: the suite's PointMaze settings (gamma 0.99, lr 3e-4,
# [256, 256]) on the lake's own observations, as on the 4x4 lake
ContinuousFrozenLakeGoal8x8-v0:
  <<: *zoo-fetch-reach
  n_timesteps: 50000
  normalize: False
  gamma: 0.99
  learning_rate: 0.0003
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_kwargs:
    start: random
