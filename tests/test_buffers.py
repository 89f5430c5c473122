import re

import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import sb3_rfpg
from sb3_rfpg import RFPG, StateQuantityReplayBuffer, StateQuantitySamples
from sb3_rfpg_envs import ContinuousFrozenLakeEnv

OBSERVATION_SPACE = spaces.Box(-1e4, 1e4, shape=(2,), dtype=np.float32)
ACTION_SPACE = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
ONE_STEP = np.array([1.0, 0.0], dtype=np.float32)


def make_buffer(n_envs: int = 1, **kwargs) -> StateQuantityReplayBuffer:
    return StateQuantityReplayBuffer(100, OBSERVATION_SPACE, ACTION_SPACE, device="cpu", n_envs=n_envs, **kwargs)


def w_of(step: np.ndarray, env_idx: np.ndarray) -> np.ndarray:
    """The w reported at ``step`` by env ``env_idx``: -1, 0 and +1 in turn."""
    return (step + env_idx) % 3 - 1


def fill(buffer: StateQuantityReplayBuffer, n_steps: int) -> None:
    """
    Add ``n_steps`` transitions per env: the observation is (step, env index), the next observation
    (step + 1, env index), w follows ``w_of`` and the reward is always 999.
    """
    env_idx = np.arange(buffer.n_envs)
    for step in range(n_steps):
        obs = np.stack([np.full(buffer.n_envs, step), env_idx], axis=1).astype(np.float32)
        infos = [{"state_quantity": int(w)} for w in w_of(step, env_idx)]
        buffer.add(
            obs,
            obs + ONE_STEP,
            np.zeros((buffer.n_envs, 2), dtype=np.float32),
            np.full(buffer.n_envs, 999.0),
            np.zeros(buffer.n_envs),
            infos,
        )


@pytest.mark.parametrize("n_envs", [1, 2])
@pytest.mark.parametrize("optimize_memory_usage", [False, True])
def test_stores_state_quantity_not_reward(n_envs, optimize_memory_usage):
    buffer = make_buffer(n_envs, optimize_memory_usage=optimize_memory_usage, handle_timeout_termination=False)
    fill(buffer, 30)
    samples = buffer.sample(256)
    assert isinstance(samples, StateQuantitySamples)
    assert "rewards" not in StateQuantitySamples._fields and not hasattr(samples, "rewards")

    observations = samples.observations.numpy()
    step, env_idx = observations[:, 0], observations[:, 1]
    np.testing.assert_array_equal(samples.state_quantities.numpy()[:, 0], w_of(step, env_idx))
    np.testing.assert_array_equal(samples.next_observations.numpy(), observations + ONE_STEP)
    for tensor in samples:
        assert tensor.shape[0] == 256
    assert samples.state_quantities.shape == samples.dones.shape == (256, 1)
    # All three values of w are sampled
    assert set(np.unique(samples.state_quantities.numpy())) == {-1.0, 0.0, 1.0}
    assert not np.any(buffer.rewards == 999)


@pytest.mark.parametrize(
    "info, match",
    [
        ({}, r"needs info\['state_quantity'\].*env 1 did not report it"),
        ({"state_quantity": float("nan")}, "finite number in \\[-1, 1\\].*nan"),
        ({"state_quantity": float("inf")}, "finite number"),
        ({"state_quantity": 1.5}, "finite number in \\[-1, 1\\].*1.5"),
        ({"state_quantity": -2}, "finite number in \\[-1, 1\\].*-2"),
        ({"state_quantity": "goal"}, "finite number.*'goal'"),
        ({"state_quantity": None}, "finite number.*None"),
        ({"state_quantity": [0, 1]}, "finite number"),
    ],
    ids=["missing", "nan", "inf", "above", "below", "string", "None", "list"],
)
def test_invalid_state_quantity(info, match):
    buffer = make_buffer(n_envs=2)
    with pytest.raises(ValueError, match=match):
        buffer.add(
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.zeros(2),
            np.zeros(2),
            [{"state_quantity": 0}, info],
        )
    # Nothing was stored
    assert buffer.pos == 0 and not buffer.full


def test_missing_state_quantity_message_names_real_helpers():
    buffer = make_buffer()
    with pytest.raises(ValueError) as error:
        buffer.add(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1), np.zeros(1), [{}])
    for name in re.findall(r"sb3_rfpg\.(\w+)", str(error.value)):
        assert hasattr(sb3_rfpg, name), f"the message names sb3_rfpg.{name}, which does not exist"


@pytest.mark.parametrize("handle_timeout_termination", [True, False])
def test_timeouts_are_not_terminal(handle_timeout_termination):
    buffer = make_buffer(handle_timeout_termination=handle_timeout_termination)
    # (done, truncated, w): a truncation, a termination in a target state, a general step
    transitions = [(True, True, 0), (True, False, 1), (False, False, 0)]
    for done, truncated, w in transitions:
        buffer.add(
            np.zeros((1, 2)),
            np.zeros((1, 2)),
            np.zeros((1, 2)),
            np.zeros(1),
            np.array([done]),
            [{"state_quantity": w, "TimeLimit.truncated": truncated}],
        )
    samples = buffer._get_samples(np.arange(3))
    expected_dones = [0.0 if handle_timeout_termination else 1.0, 1.0, 0.0]
    np.testing.assert_array_equal(samples.dones.numpy()[:, 0], expected_dones)
    np.testing.assert_array_equal(samples.state_quantities.numpy()[:, 0], [0, 1, 0])


def test_vec_normalize_normalises_observations_not_state_quantities():
    env = VecNormalize(DummyVecEnv([ContinuousFrozenLakeEnv]), norm_obs=True, norm_reward=True)
    env.obs_rms.mean = np.array([1.0, 2.0])
    env.obs_rms.var = np.array([4.0, 9.0])
    env.ret_rms.var = np.array(100.0)
    buffer = make_buffer()
    fill(buffer, 30)
    samples = buffer._get_samples(np.arange(30), env=env)
    raw = buffer.observations[:30, 0]
    np.testing.assert_allclose(samples.observations.numpy(), env.normalize_obs(raw), rtol=1e-6)
    np.testing.assert_allclose(samples.next_observations.numpy(), env.normalize_obs(raw + ONE_STEP), rtol=1e-6)
    # w is not divided by the return's standard deviation (10 here), as a reward would be
    np.testing.assert_array_equal(samples.state_quantities.numpy()[:, 0], w_of(np.arange(30), 0))


def test_terminal_observation_is_stored_as_next_observation():
    # A 2x2 lake: S at (0.5, 0.5), the goal to its right, a hole below it. One full step reaches any cell.
    def make_env():
        return TimeLimit(ContinuousFrozenLakeEnv(desc=["SG", "HF"], slip_prob=0.0, speed=1.0), max_episode_steps=4)

    env = make_vec_env(make_env, n_envs=2, seed=0, vec_env_cls=DummyVecEnv)
    # learning_starts > total steps: no update, only uniformly random actions
    model = RFPG("MlpPolicy", env, learning_starts=1000, policy_kwargs=dict(net_arch=[16, 16]), seed=0)
    model.learn(400)
    buffer = model.replay_buffer
    n_steps = buffer.pos
    assert n_steps == 200
    state_quantity = make_env().unwrapped.state_quantity
    start = np.array([0.5, 0.5], dtype=np.float32)
    n_terminated = n_truncated = 0
    for env_idx in range(2):
        obs = buffer.observations[:n_steps, env_idx]
        next_obs = buffer.next_observations[:n_steps, env_idx]
        dones = buffer.dones[:n_steps, env_idx].astype(bool)
        timeouts = buffer.timeouts[:n_steps, env_idx].astype(bool)
        w = buffer.state_quantities[:n_steps, env_idx]
        # w is the state quantity of the stored next state, and a terminal state is a special one
        np.testing.assert_array_equal(w, state_quantity(next_obs))
        np.testing.assert_array_equal(dones & ~timeouts, w != 0)
        # Within an episode, the next observation is the next step's observation ...
        within = ~dones[:-1]
        np.testing.assert_array_equal(next_obs[:-1][within], obs[1:][within])
        # ... and at its end, it is the terminal observation, not the reset observation
        np.testing.assert_array_equal(obs[1:][dones[:-1]], np.broadcast_to(start, obs[1:][dones[:-1]].shape))
        assert np.all(state_quantity(next_obs[dones & ~timeouts]) != 0)
        assert not np.any(np.all(next_obs[dones] == start, axis=1))
        n_terminated += int((dones & ~timeouts).sum())
        n_truncated += int(timeouts.sum())
    assert n_terminated > 10 and n_truncated > 0, "the episodes must end both ways for the test to mean anything"

    samples = buffer._get_samples(np.arange(n_steps))
    special = samples.state_quantities.numpy()[:, 0] != 0
    np.testing.assert_array_equal(samples.dones.numpy()[:, 0].astype(bool), special)


@pytest.mark.parametrize("n_envs", [1, 2])
@pytest.mark.parametrize("optimize_memory_usage", [False, True])
def test_sample_targets(n_envs, optimize_memory_usage):
    buffer = make_buffer(n_envs, optimize_memory_usage=optimize_memory_usage, handle_timeout_termination=False)
    assert buffer.sample_targets(8) is None  # nothing stored yet
    fill(buffer, 30)
    samples = buffer.sample_targets(512)
    assert isinstance(samples, StateQuantitySamples) and len(samples.observations) == 512
    observations = samples.observations.numpy()
    step, env_idx = observations[:, 0], observations[:, 1]
    # Only transitions into a target, every one of them, and with their own next observation
    assert np.all(samples.state_quantities.numpy() == 1) and np.all(w_of(step, env_idx) == 1)
    assert len(np.unique(observations, axis=0)) == 10 * n_envs
    np.testing.assert_array_equal(samples.next_observations.numpy(), observations + ONE_STEP)


def test_sample_targets_follows_overwrites():
    # A buffer of 100 after 130 steps: the first 30 steps are gone, and so are their targets
    buffer = make_buffer(1)
    fill(buffer, 30)
    assert len(buffer.target_indices()) == 10
    fill(buffer, 100)  # steps 0..99 again, now 30..99 of the first pass are overwritten too
    fill(buffer, 30)
    samples = buffer.sample_targets(1000)
    steps = samples.observations.numpy()[:, 0]
    expected = {step for step in range(100) if w_of(np.array(step), np.array(0)) == 1}
    assert set(steps.astype(int)) == expected


def add_steps(buffer: StateQuantityReplayBuffer, steps: list[tuple[int, bool, bool]]) -> None:
    """Add one transition per (w, done, truncated) to a one-env buffer; the observation is the step's index."""
    for step, (w, done, truncated) in enumerate(steps):
        obs = np.array([[step, 0.0]], dtype=np.float32)
        infos = [{"state_quantity": w, "TimeLimit.truncated": truncated}]
        buffer.add(obs, obs + ONE_STEP, np.zeros((1, 2)), np.zeros(1), np.array([done]), infos)


def test_segment_outcomes():
    buffer = make_buffer()
    # A path into a target (3 steps), one into a failure (2 steps), one cut by the time limit (2 steps), a target
    # that does not end the episode (2 steps), then a running segment (1 step)
    w_done_truncated = [(0, False, False), (0, False, False), (1, True, False)]
    w_done_truncated += [(0, False, False), (-1, True, False)]
    w_done_truncated += [(0, False, False), (0, True, True)]
    w_done_truncated += [(0, False, False), (1, False, False)]
    w_done_truncated += [(0, False, False)]
    add_steps(buffer, w_done_truncated)
    samples = buffer._get_samples(np.arange(len(w_done_truncated)))
    np.testing.assert_array_equal(samples.steps_to_outcome.numpy()[:, 0], [3, 2, 1, 2, 1, -1, -1, 2, 1, -1])
    np.testing.assert_array_equal(samples.outcomes.numpy()[:, 0], [1, 1, 1, -1, -1, 0, 0, 1, 1, 0])


def test_segment_outcomes_follow_overwrites():
    # A buffer of 100: the segment of 120 steps into a target overwrites its own beginning, and a later one of 10 steps
    # overwrites the first 10 positions again
    buffer = make_buffer()
    add_steps(buffer, [(0, False, False)] * 119 + [(1, True, False)])
    steps = buffer._get_samples(np.arange(100)).steps_to_outcome.numpy()[:, 0]
    # Position p holds step 100 + p for p < 20 (steps_to_outcome 20 - p), step p otherwise (120 - p)
    np.testing.assert_array_equal(steps, np.where(np.arange(100) < 20, 20 - np.arange(100), 120 - np.arange(100)))
    add_steps(buffer, [(0, False, False)] * 10)
    steps = buffer._get_samples(np.arange(100)).steps_to_outcome.numpy()[:, 0]
    assert np.all(steps[20:30] == -1) and np.all(steps[:20] == 20 - np.arange(20))
