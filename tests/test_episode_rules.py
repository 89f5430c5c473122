"""The discount, the holds of random actions and the waypoints that RFPG derives from the env where they are unset."""

import gymnasium as gym
import pytest
from gymnasium.wrappers import TimeLimit
from helpers import ENV_ID, TINY
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

from sb3_rfpg import RFPG
from sb3_rfpg.episodes import discount_for, goal_discount_for, longest_hold_for, settings_from_time_limit, time_limit

# The 4x4 goal lake, its goal a frozen cell drawn in every episode
GOAL_LAKE = "ContinuousFrozenLakeGoal-v0"


@pytest.mark.parametrize("limit, gamma", [(10, 0.95), (40, 0.95), (50, 0.96), (100, 0.98), (200, 0.99), (1000, 0.99)])
def test_discount_for_a_time_limit(limit, gamma):
    assert discount_for(limit) == pytest.approx(gamma)


def test_discount_without_a_time_limit():
    assert discount_for(None) == 0.99


@pytest.mark.parametrize(
    "limit, gamma", [(10, 0.95), (50, 0.95), (190, 0.95), (200, 20 / 21), (300, 30 / 31), (600, 60 / 61), (5000, 0.99)]
)
def test_discount_on_a_goal_task_peaks_the_gain_of_a_step_at_a_tenth_of_the_episode(limit, gamma):
    # A goal d steps away gains (1 - gamma) gamma^d per step towards it, most at gamma = d / (d + 1), here d = T / 10
    assert goal_discount_for(limit) == pytest.approx(gamma)
    distance = longest_hold_for(limit, goal_task=True)
    if 0.95 < gamma < 0.99:
        gains = [(1 - g) * g**distance for g in (gamma - 0.005, gamma, gamma + 0.005)]
        assert gains[1] == max(gains)
    assert goal_discount_for(None) == 0.99


@pytest.mark.parametrize("limit, held", [(5, 1), (50, 5), (100, 10), (300, 30), (5000, 100), (None, 100)])
def test_holds_on_a_goal_task_are_a_tenth_of_the_episode(limit, held):
    assert longest_hold_for(limit, goal_task=True) == held


@pytest.mark.parametrize("limit", [5, 50, 1000, None])
def test_holds_elsewhere_are_100_steps(limit):
    assert longest_hold_for(limit, goal_task=False) == 100


def test_the_time_limit_of_a_registered_env_and_of_a_wrapped_one():
    assert time_limit(make_vec_env(ENV_ID)) == 100
    assert time_limit(make_vec_env(ENV_ID, env_kwargs=dict(max_episode_steps=30))) == 30
    # An env made from its class has no spec: its TimeLimit wrapper says how long its episodes are
    lake = gym.make(ENV_ID).unwrapped
    assert time_limit(make_vec_env(lambda: type(lake)())) is None
    assert time_limit(make_vec_env(lambda: TimeLimit(type(lake)(), 40))) == 40
    assert time_limit(None) is None
    # The worker processes of a SubprocVecEnv are asked only for what their envs have
    assert time_limit(make_vec_env(type(lake), n_envs=2, vec_env_cls=SubprocVecEnv)) is None


def test_unset_settings_come_from_the_time_limit_and_are_logged(capsys):
    model = RFPG("MlpPolicy", ENV_ID, verbose=1, **TINY)
    assert model.gamma == pytest.approx(0.98) and model.random_action_repeat == 100
    assert model._random_actions.max_repeat == 100
    assert "RFPG: time limit 100: gamma 0.980, random actions held up to 100 steps" in capsys.readouterr().out.splitlines()


def test_goal_tasks_take_gamma_and_the_holds_from_a_tenth_of_the_episode(capsys):
    model = RFPG("MultiInputPolicy", GOAL_LAKE, verbose=1, **TINY)
    assert model.gamma == pytest.approx(0.95) and model.random_action_repeat == 10
    assert "RFPG: time limit 100: gamma 0.950, random actions held up to 10 steps" in capsys.readouterr().out.splitlines()
    model = RFPG("MultiInputPolicy", make_vec_env("ContinuousFrozenLakeGoal8x8-v0"), **TINY)
    # The value targets and the planner's distances read the same gamma
    assert model.gamma == model.imagination.gamma == model.planner.gamma == pytest.approx(20 / 21)
    assert model.random_action_repeat == 20
    # A time limit under 20 steps leaves no hold: plain epsilon-greedy, and the line says so
    RFPG("MultiInputPolicy", make_vec_env(GOAL_LAKE, env_kwargs=dict(max_episode_steps=10)), verbose=1, **TINY)
    line = "RFPG: time limit 10: gamma 0.950, random actions not held (plain epsilon-greedy)"
    assert line in capsys.readouterr().out.splitlines()


def test_goal_tasks_plan_waypoints_in_training_unless_told_not_to(capsys):
    model = RFPG("MultiInputPolicy", "ContinuousFrozenLakeGoal8x8-v0", verbose=1, **TINY)
    assert model.waypoints and model.planner.in_training and model.policy.goal_planner == model.planner.retarget
    assert "RFPG: waypoints towards goals beyond 13 steps" in capsys.readouterr().out.splitlines()
    plain = RFPG("MultiInputPolicy", GOAL_LAKE, waypoints=False, verbose=1, **TINY)
    assert plain.planner is None and plain.policy.goal_planner is None
    assert "waypoints" not in capsys.readouterr().out
    # A task without goals has none, and is told so where it asks for them
    assert RFPG("MlpPolicy", ENV_ID, **TINY).planner is None
    with pytest.raises(ValueError, match="needs a goal-conditioned task"):
        RFPG("MlpPolicy", ENV_ID, waypoints=True, **TINY)


def test_given_settings_are_kept_and_nothing_is_logged(capsys):
    model = RFPG("MlpPolicy", ENV_ID, gamma=0.9, random_action_repeat=3, verbose=1, **TINY)
    assert model.gamma == 0.9 and model.random_action_repeat == 3
    assert "time limit" not in capsys.readouterr().out
    # Only the unset one is derived, and only it is named
    gamma, held, derived = settings_from_time_limit(make_vec_env(ENV_ID), gamma=None, random_action_repeat=7)
    assert (gamma, held, derived) == (pytest.approx(0.98), 7, "time limit 100: gamma 0.980")


def test_a_loaded_model_keeps_its_own_settings(tmp_path):
    RFPG("MlpPolicy", ENV_ID, **TINY).save(tmp_path / "model")
    # Loaded with an env of another time limit
    loaded = RFPG.load(tmp_path / "model", env=make_vec_env(ENV_ID, env_kwargs=dict(max_episode_steps=30)))
    assert loaded.gamma == pytest.approx(0.98) and loaded.random_action_repeat == 100
