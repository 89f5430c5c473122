"""Learning checks: RFPG must actually solve the lakes, with no reward.

``test_learns_the_lake`` is CI-sized (7,500 steps on the 4x4 lake): it fails if learning is broken.
``test_learns_the_lake_from_unbounded_observations`` (slow) is the same lake in other units, with infinite bounds: the
running standardisation of the observation must carry it.
``test_learns_the_long_lake`` (slow) is the long-horizon check. On the 8x8 lake the start is about 50 steps from the
goal; with the defaults (imagined value targets over ``horizon=5`` steps) seeds 0, 1 and 3 are at 100 % from 8,000
steps on, where one-step targets (``horizon=1``, the other defaults unchanged) are at 0 % up to 14,000 steps (seed 0 up
to 16,000). The checks train 12,000 steps, half as many again as the defaults need, and take the majority of the three
seeds, so that a floating-point trajectory of another CPU that learns a little later, or one seed's luck, decides
neither.
``test_learns_the_goal_lake_with_random_goals`` is the goal-conditioned check: the defaults on the 4x4 goal lake with
random goals, on a majority of three seeds; without relabelling (slow) the same seeds stay below the threshold.
``test_waypoints_take_far_goals_around_a_wall`` is the waypoint check: on a lake whose far goals lie behind a wall
of holes, the same model with waypoints reaches more of them than without, on a majority of three seeds.
``test_held_random_actions_find_a_goal_that_random_steps_never_reach`` is the exploration check: an open lake whose goal
a uniformly random action at every step almost never reaches, solved by the defaults' held random actions and by no
run without them.
The slow tests run the benchmark protocol on more seeds, the long lake, and the runs that show a check can fail.
"""

from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TransformObservation

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg import RFPG
from sb3_rfpg.novelty import NoveltyRFPG
from sb3_rfpg_envs.continuous_frozen_lake import OPEN_MAP

LAKE4, LAKE8 = "ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"


def success_rate(
    model: RFPG, env_id: str = LAKE4, n_episodes: int = 20, first_seed: int = 1000, env: gym.Env | None = None, **env_kwargs
) -> float:
    """Success of the deterministic policy from the fixed start, with the 10 % slip (on ``env`` where it is given)."""
    env = gym.make(env_id, **env_kwargs) if env is None else env
    successes = 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=first_seed + episode)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
        successes += info["is_success"]
    return successes / n_episodes


def train(seed: int, n_steps: int, env_id: str = LAKE4, **kwargs) -> RFPG:
    model = RFPG("MlpPolicy", gym.make(env_id, start="random"), seed=seed, **kwargs)
    return model.learn(n_steps)


def test_learns_the_lake():
    assert success_rate(train(seed=0, n_steps=7_500)) >= 0.8


def unbounded_lake(env: gym.Env) -> gym.Env:
    """The lake's position in other units, 100 x + 1000, in a space with infinite bounds (as Fetch's or PointMaze's)."""
    space = spaces.Box(-np.inf, np.inf, (2,), np.float32)
    return TransformObservation(env, lambda obs: (100 * obs + 1000).astype(np.float32), space)


def unbounded_lake_success(standardized: bool = True) -> float:
    model = RFPG("MlpPolicy", unbounded_lake(gym.make(LAKE4, start="random")), seed=0)
    if not standardized:
        # No statistics: the networks see the raw coordinates
        model.observation_statistics = None
    model.learn(7_500)
    return success_rate(model, env=unbounded_lake(gym.make(LAKE4)))


@pytest.mark.slow
def test_learns_the_lake_from_unbounded_observations():
    # The running statistics standardise what the space's bounds cannot: seed 0 is at 100 %, as on the bounded lake
    assert unbounded_lake_success() >= 0.8


@pytest.mark.slow
def test_unstandardised_unbounded_observations_do_not_learn():
    # The check above can fail: the raw positions, 1000 to 1400, leave seed 0 at 0 %
    assert unbounded_lake_success(standardized=False) < 0.5


@pytest.mark.slow
def test_broken_value_propagation_does_not_learn():
    # The check above can fail: with gamma = 0 the value of the goal never reaches the start
    assert success_rate(train(seed=0, n_steps=3_000, gamma=0.0)) < 0.5


LONG_LAKE_SEEDS = (0, 1, 3)
LONG_LAKE_STEPS = 12_000


def holds_for_most(check: Callable[[int], bool], seeds: Sequence[int]) -> bool:
    """Whether ``check(seed)`` holds for most of ``seeds``, running only as many as it takes to decide."""
    needed = len(seeds) // 2 + 1
    held = 0
    for n_run, seed in enumerate(seeds, start=1):
        held += bool(check(seed))
        if held >= needed or held + len(seeds) - n_run < needed:
            break
    return held >= needed


def long_lake_success(seed: int, **kwargs) -> float:
    return success_rate(train(seed=seed, n_steps=LONG_LAKE_STEPS, env_id=LAKE8, **kwargs), env_id=LAKE8)


@pytest.mark.slow
def test_learns_the_long_lake():
    assert holds_for_most(lambda seed: long_lake_success(seed) >= 0.8, LONG_LAKE_SEEDS)


@pytest.mark.slow
def test_one_step_targets_are_too_slow_for_the_long_lake():
    # The check above can fail: with one-step value targets the goal's value has not reached the start by then
    assert holds_for_most(lambda seed: long_lake_success(seed, horizon=1) < 0.5, LONG_LAKE_SEEDS)


def test_holds_for_most_stops_when_decided():
    runs: list[int] = []

    def check(seed: int) -> bool:
        runs.append(seed)
        return seed != 1

    assert holds_for_most(check, (0, 2, 1)) and runs == [0, 2]
    runs.clear()
    assert not holds_for_most(lambda seed: check(seed) and seed == 0, (1, 2, 0)) and runs == [1, 2]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_learns_the_lake_benchmark_protocol(seed):
    assert success_rate(train(seed=seed, n_steps=20_000), n_episodes=50) >= 0.9


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3])
def test_learns_the_long_lake_benchmark_protocol(seed):
    assert success_rate(train(seed=seed, n_steps=10_000, env_id=LAKE8), env_id=LAKE8, n_episodes=50) >= 0.9


GOAL_LAKE_SEEDS = (0, 1, 2)
GOAL_LAKE_STEPS = 6_000


def goal_lake_success(seed: int, n_steps: int = GOAL_LAKE_STEPS, n_episodes: int = 30, **kwargs) -> float:
    """Success on the 4x4 goal lake with a random goal (a frozen cell) per episode, from the fixed start."""
    env = gym.make("ContinuousFrozenLakeGoal-v0", goal="random", start="random")
    model = RFPG("MultiInputPolicy", env, seed=seed, **kwargs).learn(n_steps)
    return success_rate(model, "ContinuousFrozenLakeGoal-v0", n_episodes, first_seed=10_000, goal="random")


def test_learns_the_goal_lake_with_random_goals():
    # The defaults (relabelled goals, waypoints, gamma 0.95 and random actions held up to 10 steps from the time limit of
    # 100, A-target deployed): seeds 0, 1 and 2 are at 97, 100 and 100 % at 6,000 steps
    assert holds_for_most(lambda seed: goal_lake_success(seed) >= 0.75, GOAL_LAKE_SEEDS)


@pytest.mark.slow
def test_goals_that_are_not_relabelled_learn_the_goal_lake_slower():
    # The check above can fail: without relabelling seeds 0, 1 and 2 are at 63, 63 and 50 %
    no_relabelling = dict(replay_buffer_kwargs=dict(n_sampled_goal=0))
    assert holds_for_most(lambda seed: goal_lake_success(seed, **no_relabelling) < 0.75, GOAL_LAKE_SEEDS)


@pytest.mark.slow
def test_broken_goal_values_do_not_learn_the_goal_lake():
    # The check above can fail: with gamma = 0 the value of a goal never reaches the states a step or more away from it,
    # and seeds 0, 1 and 2 are at 13, 10 and 13 % at 6,000 steps
    assert holds_for_most(lambda seed: goal_lake_success(seed, gamma=0.0) < 0.5, GOAL_LAKE_SEEDS)


# A 6x6 goal lake with a wall of holes across its third row, open at the right edge: a goal below the wall is reached
# from the fixed start only by a detour to the gap, well beyond one reach of A towards the goal
WALLED_LAKE = {
    "desc": ["SFFFFF", "FFFFFF", "HHHHFF", "FFFFFF", "FFFFFF", "FFFFFG"],
    "goal": "random",
    "max_episode_steps": 100,
}
WALLED_LAKE_SEEDS = (0, 1, 2)


def waypoint_gain(seed: int, n_steps: int) -> tuple[float, float]:
    """
    The walled lake trained from random starts with the defaults (waypoints in training too), and the same model's
    success from the fixed start with and without a plan, on the same goals.

    :return: the success with waypoints, and without
    """
    env = gym.make("ContinuousFrozenLakeGoal-v0", start="random", **WALLED_LAKE)
    model = RFPG("MultiInputPolicy", env, seed=seed).learn(n_steps)
    with_plan = success_rate(model, "ContinuousFrozenLakeGoal-v0", 50, first_seed=10_000, **WALLED_LAKE)
    planner, model.policy.goal_planner = model.policy.goal_planner, None
    without_plan = success_rate(model, "ContinuousFrozenLakeGoal-v0", 50, first_seed=10_000, **WALLED_LAKE)
    model.policy.goal_planner = planner
    return with_plan, without_plan


def test_waypoints_take_far_goals_around_a_wall():
    # After 10,000 steps seeds 0, 1 and 2 reach 100, 100 and 98 % of the goals with waypoints, and 52, 58 and 52 %
    # without (A deployed, models trained without waypoints: 54, 50 and 54 %): the goals below the wall are what A-target
    # alone misses
    def ahead(seed: int) -> bool:
        with_plan, without_plan = waypoint_gain(seed, 10_000)
        return with_plan >= without_plan + 0.2

    assert holds_for_most(ahead, WALLED_LAKE_SEEDS)


@pytest.mark.slow
def test_waypoints_of_a_young_value_are_not_ahead():
    # The check above can fail: after 5,000 steps G's distances are not yet the lake's, and the plans gain little or lose.
    # Seeds 0, 1 and 2 reach 32, 10 and 10 % with waypoints, 34, 20 and 30 % without
    def ahead(seed: int) -> bool:
        with_plan, without_plan = waypoint_gain(seed, 5_000)
        return with_plan >= without_plan + 0.2

    assert not holds_for_most(ahead, WALLED_LAKE_SEEDS)


OPEN_LAKE = {"desc": OPEN_MAP, "max_episode_steps": 150}
OPEN_LAKE_SEEDS = (0, 1, 2)
OPEN_LAKE_STEPS = 7_000


def open_lake_run(seed: int, **kwargs) -> tuple[float, int]:
    """
    The open 6x6 lake (no holes, the goal in the corner opposite the fixed start), trained from the fixed start.

    :return: the deterministic policy's success, and the transitions into the goal stored in training
    """
    model = RFPG("MlpPolicy", gym.make(LAKE4, **OPEN_LAKE), seed=seed, **kwargs).learn(OPEN_LAKE_STEPS)
    return success_rate(model, LAKE4, **OPEN_LAKE), len(model.replay_buffer.target_indices())


def test_held_random_actions_find_a_goal_that_random_steps_never_reach():
    # A uniformly random action at every step reaches the open lake's goal in 1 of 2,000 episodes, held random
    # actions in 19 % (benchmarks/results/random_policy.md). With the defaults' all-random phase seeds 0, 1 and 2
    # store 24, 46 and 25 transitions into the goal and are at 10, 100 and 100 % after 7,000 steps
    assert holds_for_most(lambda seed: open_lake_run(seed)[0] >= 0.8, OPEN_LAKE_SEEDS)


@pytest.mark.slow
def test_random_steps_never_finish_the_open_lake():
    # The check above can fail: with random_action_repeat=1 the all-random phase takes a new random action at every
    # step, which never gets to the goal, so no target is stored and G has nothing to climb (the paper's condition (2))
    success, n_targets = open_lake_run(seed=0, random_action_repeat=1)
    assert n_targets == 0 and success < 0.5


def weak_valley_success(seed: int, n_steps: int, n_episodes: int = 10, **kwargs) -> tuple[float, int]:
    """
    MountainCar with a weaker engine (power 0.001) and 200 steps: rocking with the velocity reaches the flag in about
    120 steps, and random actions, held or not, almost never do.

    :return: the deterministic policy's success, and the training episodes that reached the flag
    """
    env = gym.make("RewardFreeMountainCarContinuous-v0", power=0.001, max_episode_steps=200)
    algorithm = NoveltyRFPG if "novelty_source" in kwargs else RFPG
    model = algorithm("MlpPolicy", env, seed=seed, policy_kwargs=dict(net_arch=[64, 64]), **kwargs).learn(n_steps)
    n_reached = len(model.replay_buffer.target_indices())
    eval_env = gym.make("RewardFreeMountainCarContinuous-v0", power=0.001, max_episode_steps=200)
    successes = 0
    for episode in range(n_episodes):
        obs, _ = eval_env.reset(seed=1000 + episode)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = eval_env.step(model.predict(obs, deterministic=True)[0])
        successes += info["is_success"]
    return successes / n_episodes, n_reached


@pytest.mark.slow
@pytest.mark.parametrize("source", ["rnd", "disagreement"])
def test_novelty_reaches_the_flag_of_the_weak_valley(source):
    # Seed 0 reaches the flag in training after 10,000-13,000 steps with either source, and its policy is at 100 % at
    # 16,000 (docs/algorithm.md, "Disagreement")
    success, n_reached = weak_valley_success(seed=0, n_steps=16_000, novelty_coef=1.0, novelty_source=source)
    assert n_reached > 0 and success >= 0.8


@pytest.mark.slow
def test_held_random_actions_never_reach_the_flag_of_the_weak_valley():
    # The check above can fail: with the default exploration every action is random until the first outcome
    assert weak_valley_success(seed=0, n_steps=16_000) == (0.0, 0)
