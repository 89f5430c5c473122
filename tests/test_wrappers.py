import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

from sb3_rfpg import RFPG, StateQuantityWrapper


def mountain_car(**kwargs):
    return StateQuantityWrapper(gym.make("MountainCarContinuous-v0"), is_target=lambda obs: obs[..., 0] >= 0.45, **kwargs)


def test_reports_state_quantity_and_keeps_reward():
    env = mountain_car()
    check_env(env)
    _, info = env.reset(seed=0)
    assert info["state_quantity"] == 0 and info["is_success"] is False
    inner = gym.make("MountainCarContinuous-v0")
    inner.reset(seed=0)
    action = np.array([0.5], dtype=np.float32)
    _, reward, terminated, _, info = env.step(action)
    _, inner_reward, _, _, _ = inner.step(action)
    assert reward == inner_reward and not terminated and info["state_quantity"] == 0


@pytest.mark.parametrize("terminate", [True, False])
def test_target_and_failure_states(terminate):
    # Pendulum never terminates by itself: the wrapper decides
    env = StateQuantityWrapper(
        gym.make("Pendulum-v1"),
        is_target=lambda obs: bool(obs[0] > 0.99),
        is_failure=lambda obs, info: bool(obs[0] < -0.99),
        terminate=terminate,
    )
    env.reset(seed=0)
    env.unwrapped.state = np.array([0.0, 0.0])  # upright: cos(theta) = 1
    _, _, terminated, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert info["state_quantity"] == 1 and info["is_success"] and terminated == terminate
    env.reset(seed=0)
    env.unwrapped.state = np.array([np.pi, 0.0])
    _, _, terminated, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert info["state_quantity"] == -1 and not info["is_success"] and terminated == terminate


def test_vectorised_state_quantity():
    env = StateQuantityWrapper(
        gym.make("MountainCarContinuous-v0"),
        is_target=lambda obs: obs[..., 0] >= 0.45,
        is_failure=lambda obs: obs[..., 0] <= -1.15,
    )
    batch = np.array([[0.5, 0.0], [-1.2, 0.0], [0.0, 0.0]], dtype=np.float32)
    np.testing.assert_array_equal(env.state_quantity(batch), [1, -1, 0])


@pytest.mark.parametrize("bad_result", [1, 0.0, "yes", None, np.array([1, 0])])
def test_non_boolean_predicate(bad_result):
    env = StateQuantityWrapper(gym.make("MountainCarContinuous-v0"), is_target=lambda obs: bad_result)
    with pytest.raises(TypeError, match="must return a bool"):
        env.reset(seed=0)


def test_target_and_failure_at_once():
    env = StateQuantityWrapper(gym.make("MountainCarContinuous-v0"), is_target=lambda obs: True, is_failure=lambda obs: True)
    with pytest.raises(ValueError, match="both true"):
        env.reset(seed=0)


def test_invalid_arguments():
    with pytest.raises(ValueError, match="is_target, is_failure"):
        StateQuantityWrapper(gym.make("MountainCarContinuous-v0"))
    with pytest.raises(TypeError, match="callable"):
        StateQuantityWrapper(gym.make("MountainCarContinuous-v0"), is_target=0.45)


def test_rfpg_trains_on_wrapped_env():
    model = RFPG("MlpPolicy", mountain_car(), learning_starts=50, batch_size=16, policy_kwargs=dict(net_arch=[8]), seed=0)
    model.learn(120)
    assert model.replay_buffer.pos == 120
