import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium.wrappers import RescaleAction
from helpers import ENV_ID, make_model, read_progress_csv, with_readings
from stable_baselines3.common.logger import configure

from sb3_rfpg import RFPG


def rescaled_env() -> gym.Env:
    # An asymmetric action space [0, 4], so that scaled (buffer) and unscaled (env) actions differ
    return RescaleAction(gym.make(ENV_ID), np.zeros(2, dtype=np.float32), np.full(2, 4.0, dtype=np.float32))


def explore(
    exploration_rate, n_steps: int = 1000, random_action_repeat: int = 1, explore_until_outcome: bool = False
) -> tuple[RFPG, np.ndarray, np.ndarray]:
    """
    Collect ``n_steps`` with a frozen action network (no warm-up, no update).
    :return: the model, the buffer actions and whether each was random (it differs from A(s))
    """
    env = rescaled_env()
    model = make_model(
        env,
        with_readings(explore_until_outcome=explore_until_outcome),
        exploration_rate=exploration_rate,
        random_action_repeat=random_action_repeat,
        learning_starts=0,
        gradient_steps=0,
        seed=0,
    )
    model.learn(n_steps)
    buffer = model.replay_buffer
    actions = buffer.actions[: buffer.pos, 0]
    with th.no_grad():
        policy_actions = model.actor(th.as_tensor(buffer.observations[: buffer.pos, 0])).numpy()
    is_random = ~np.isclose(actions, policy_actions, atol=1e-5).all(axis=1)
    return model, actions, is_random


@pytest.mark.parametrize("exploration_rate", [0.0, 0.5, 1.0])
def test_exploration_rate(exploration_rate):
    _, actions, is_random = explore(exploration_rate)
    # 6 standard deviations of a binomial fraction over 1000 steps
    assert abs(is_random.mean() - exploration_rate) <= 6 * math.sqrt(0.25 / 1000) + 1e-9
    assert np.all(np.abs(actions) <= 1.0)
    if exploration_rate == 1.0:
        # Uniform on [-1, 1] in the scaled units of the buffer: mean 0, variance 1/3, reaching both ends
        np.testing.assert_allclose(actions.mean(axis=0), 0.0, atol=0.1)
        np.testing.assert_allclose(actions.var(axis=0), 1 / 3, atol=0.05)
        assert np.all(actions.min(axis=0) < -0.95) and np.all(actions.max(axis=0) > 0.95)


@pytest.mark.parametrize("exploration_rate", [0.0, 1.0])
def test_action_network_acts_only_where_an_env_does_not_explore(exploration_rate):
    model = make_model(rescaled_env(), exploration_rate=exploration_rate, learning_starts=0, seed=0)
    model.num_timesteps, model.current_exploration_rate = 1, exploration_rate
    model._last_obs = model.env.reset()
    calls = []
    predict = model.policy._predict
    model.policy._predict = lambda *args, **kwargs: calls.append(1) or predict(*args, **kwargs)
    actions, buffer_actions = model._sample_action(learning_starts=0)
    # The random action in the env's units [0, 4] and in the buffer's [-1, 1]
    np.testing.assert_allclose(model.policy.scale_action(actions), buffer_actions)
    assert len(calls) == (1 if exploration_rate == 0.0 else 0)


@pytest.mark.parametrize("random_action_repeat", [1, 5, 100])
def test_random_action_repeat(random_action_repeat):
    # Temporally-extended epsilon-greedy: a random action is held for min(zeta(2), random_action_repeat) steps
    exploration_rate = 0.2
    _, actions, is_random = explore(exploration_rate, n_steps=3000, random_action_repeat=random_action_repeat)
    runs = []  # lengths of the runs of one held random action
    for step in np.flatnonzero(is_random):
        if runs and is_random[step - 1] and np.array_equal(actions[step], actions[step - 1]):
            runs[-1] += 1
        else:
            runs.append(1)
    runs = np.array(runs)
    assert runs.max() <= random_action_repeat
    expected_mean = np.minimum(np.random.default_rng(0).zipf(2.0, 100_000), random_action_repeat).mean()
    assert runs.mean() == pytest.approx(expected_mean, rel=0.25)
    # Outside a run, each step starts one with probability exploration_rate
    assert len(runs) / (len(is_random) - is_random.sum() + len(runs)) == pytest.approx(exploration_rate, rel=0.2)


def test_exploration_schedule(tmp_path):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining

    env = rescaled_env()
    n_steps = 1000
    model = make_model(
        env,
        with_readings(explore_until_outcome=False),
        exploration_rate=schedule,
        random_action_repeat=1,
        learning_starts=0,
        gradient_steps=0,
        seed=0,
    )
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(n_steps, log_interval=1)

    rows = read_progress_csv(tmp_path / "progress.csv")
    assert len(rows) > 5
    for row in rows:
        progress_remaining = 1 - float(row["time/total_timesteps"]) / n_steps
        assert float(row["rollout/exploration_rate"]) == pytest.approx(schedule(progress_remaining), abs=1e-6)
    assert model.current_exploration_rate == pytest.approx(0.0)

    # The actions follow it: ~90 % random in the first 200 steps, ~10 % in the last 200
    buffer = model.replay_buffer
    with th.no_grad():
        policy_actions = model.actor(th.as_tensor(buffer.observations[:n_steps, 0])).numpy()
    is_random = ~np.isclose(buffer.actions[:n_steps, 0], policy_actions, atol=1e-5).all(axis=1)
    assert is_random[:200].mean() > 0.75 and is_random[-200:].mean() < 0.25

    model.save(tmp_path / "rfpg.zip")
    loaded = type(model).load(tmp_path / "rfpg.zip")
    assert loaded.exploration_schedule(0.25) == pytest.approx(0.25)


@pytest.mark.parametrize("explore_until_outcome", [True, False])
def test_explore_until_outcome(explore_until_outcome):
    # epsilon = 1 until the first stored w != 0 (here a hole or the goal), then the schedule's epsilon = 0
    model, _, is_random = explore(0.0, n_steps=300, explore_until_outcome=explore_until_outcome)
    if not explore_until_outcome:
        # The schedule's epsilon from the first step (this frozen A need not find an outcome at all)
        assert not is_random.any()
        return
    state_quantities = model.replay_buffer.state_quantities[: model.replay_buffer.pos, 0]
    first = int(np.flatnonzero(state_quantities != 0)[0])
    assert first >= 2, "the check needs a few steps before the first outcome"
    assert is_random[: first + 1].all() and not is_random[first + 1 :].any()
    assert model._outcome_known and model.current_exploration_rate == 0.0


def test_explore_until_outcome_waits_for_an_outcome(tmp_path):
    # MountainCar has no failures and random steps seldom reach the flag: 200 steps all random, and logged as such;
    # a saved model that has seen an outcome does not go back to epsilon = 1
    model = make_model("RewardFreeMountainCarContinuous-v0", exploration_rate=0.0, learning_starts=0, gradient_steps=0, seed=0)
    model.learn(200)
    assert not model._outcome_known and model.current_exploration_rate == 1.0
    model._outcome_known = True
    model._on_step()
    assert model.current_exploration_rate == 0.0
    model.save(tmp_path / "rfpg.zip")
    loaded = RFPG.load(tmp_path / "rfpg.zip")
    assert loaded._outcome_known and loaded.current_exploration_rate == 0.0


def test_save_load_keeps_current_exploration_rate(tmp_path):
    model = make_model(exploration_rate=lambda progress_remaining: progress_remaining, gradient_steps=0, seed=0)
    model.learn(200)
    model._total_timesteps = 400  # as if stopped half-way through learn(400)
    model._update_current_progress_remaining(model.num_timesteps, model._total_timesteps)
    model._on_step()
    assert model.current_exploration_rate == pytest.approx(0.5)
    model.save(tmp_path / "rfpg.zip")
    loaded = RFPG.load(tmp_path / "rfpg.zip")
    assert loaded.current_exploration_rate == pytest.approx(0.5)
