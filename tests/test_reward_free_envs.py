"""The reward-free variants of Gymnasium's tasks (envs/reward_free.py)."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import DDPG
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_checker import check_env

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg import RFPG
from sb3_rfpg_envs.reward_free import MOUNTAIN_CAR_GOAL_POSITION, reached_flag

MOUNTAIN_CAR = "RewardFreeMountainCarContinuous-v0"
LUNAR_LANDER = "RewardFreeLunarLanderContinuous-v3"
CARTPOLE = "RewardFreeCartPoleContinuous-v1"
ENV_IDS = [MOUNTAIN_CAR, LUNAR_LANDER, CARTPOLE]


def run_episode(env, seed, action=None):
    """One episode with random (or constant) actions: the final (w, terminated, truncated, info) and its return."""
    _, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    assert info["state_quantity"] == 0
    episode_return = 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample() if action is None else action)
        episode_return += float(reward)
        if terminated or truncated:
            return info["state_quantity"], terminated, truncated, info, episode_return
        assert info["state_quantity"] == 0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id):
    check_env(gym.make(env_id))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_specs_match_the_originals(env_id):
    original = {MOUNTAIN_CAR: "MountainCarContinuous-v0", LUNAR_LANDER: "LunarLanderContinuous-v3", CARTPOLE: "CartPole-v1"}
    env, reference = gym.make(env_id), gym.make(original[env_id])
    assert env.observation_space == reference.observation_space
    assert env.spec.reward_threshold == reference.spec.reward_threshold
    if env_id == CARTPOLE:
        assert env.action_space == gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    else:
        assert env.action_space == reference.action_space


def test_mountain_car_target_is_the_flag():
    assert reached_flag(np.array([MOUNTAIN_CAR_GOAL_POSITION, 0.0]))
    assert not reached_flag(np.array([MOUNTAIN_CAR_GOAL_POSITION - 1e-3, 0.07]))
    batch = np.array([[0.5, 0.01], [-0.5, 0.0], [0.45, 0.0]], dtype=np.float32)
    np.testing.assert_array_equal(gym.make(MOUNTAIN_CAR).get_wrapper_attr("state_quantity")(batch), [1, 0, 1])

    env = gym.make(MOUNTAIN_CAR)
    env.reset(seed=0)
    env.unwrapped.state = np.array([0.44, 0.05])  # one push from the flag
    obs, reward, terminated, _, info = env.step(np.array([1.0], dtype=np.float32))
    assert obs[0] >= MOUNTAIN_CAR_GOAL_POSITION
    assert terminated and info["state_quantity"] == 1 and info["is_success"]
    assert reward > 90  # the env's own reward passes through: +100 minus the action cost


def test_mountain_car_random_actions_time_out():
    w, terminated, truncated, _, episode_return = run_episode(gym.make(MOUNTAIN_CAR), seed=0)
    assert (w, terminated, truncated) == (0, False, True)
    assert episode_return < 0  # only the action cost


def test_lunar_lander_crash_is_a_failure():
    env = gym.make(LUNAR_LANDER)
    # Engines off: the lander falls and crashes
    w, terminated, _, info, episode_return = run_episode(env, seed=0, action=np.array([-1.0, 0.0], dtype=np.float32))
    assert terminated and w == -1 and info["crashed"] and not info["is_success"]
    assert episode_return < -50  # the env's crash penalty passes through


def test_cartpole_has_only_failures():
    env = gym.make(CARTPOLE)
    w, terminated, truncated, info, _ = run_episode(env, seed=0, action=np.array([1.0], dtype=np.float32))
    assert (w, terminated, truncated) == (-1, True, False) and not info["is_success"]
    # Without targets, an episode that survives ends by the time limit, with w = 0
    env = gym.make(CARTPOLE, max_episode_steps=3)
    w, terminated, truncated, info, episode_return = run_episode(env, seed=0)
    assert (w, terminated, truncated, episode_return) == (0, False, True, 3.0) and not info["is_success"]


class RecordSteps(BaseCallback):
    """The w and the reward of every env step of a training run."""

    def __init__(self):
        super().__init__()
        self.state_quantities: list[float] = []
        self.rewards: list[float] = []

    def _on_step(self) -> bool:
        self.state_quantities += [info["state_quantity"] for info in self.locals["infos"]]
        self.rewards += list(self.locals["rewards"])
        return True


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rfpg_learns_from_w_and_ddpg_from_the_reward(env_id):
    # RFPG stores the w that the env reports at each step, DDPG the env's own reward, which the wrapper passes through
    kwargs = dict(learning_starts=50, batch_size=16, policy_kwargs={"net_arch": [16]}, seed=0)
    for algorithm, stored in ((RFPG, "state_quantities"), (DDPG, "rewards")):
        steps = RecordSteps()
        model = algorithm("MlpPolicy", gym.make(env_id), **kwargs).learn(120, callback=steps)
        buffer = model.replay_buffer
        np.testing.assert_allclose(getattr(buffer, stored)[: buffer.pos, 0], getattr(steps, stored), rtol=1e-6)
    assert set(steps.state_quantities) <= {-1.0, 0.0, 1.0}
