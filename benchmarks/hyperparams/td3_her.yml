# TD3 with hindsight experience replay (SB3's HerReplayBuffer, the 'future' strategy with 4 sampled goals, as the
# zoo's FetchReach configs) on the goal-conditioned lakes (envs/goal_lake.py), sparse reward r = w for the desired goal:
# python -m benchmarks.train --algo td3 --env ContinuousFrozenLakeGoal-v0 -conf benchmarks/hyperparams/td3_her.yml
# The suite's networks, batch size and warm-up; the rest are the library's defaults. Training draws random starts and
# the map's goal; the suite evaluates from the fixed start to the goal G, as every other row.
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
