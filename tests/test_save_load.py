import inspect
from copy import deepcopy

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import ENV_ID, NETWORKS, OPTIMIZED_NETWORKS, make_model, nested_equal, sample_observations
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

from sb3_rfpg import RFPG, StateQuantityReplayBuffer
from sb3_rfpg.features import BoxNormalizeExtractor
from sb3_rfpg_envs import ContinuousFrozenLakeEnv


class CustomBuffer(StateQuantityReplayBuffer):
    pass


def test_save_load(tmp_path):
    model = make_model(seed=0)
    model.learn(300)
    observations = sample_observations()
    actions, _ = model.predict(observations, deterministic=True)
    model.save(tmp_path / "rfpg.zip")

    loaded = RFPG.load(tmp_path / "rfpg.zip")
    np.testing.assert_array_equal(loaded.predict(observations, deterministic=True)[0], actions)
    for name in NETWORKS:
        # The aliases point into the loaded policy, and hold the saved weights
        assert getattr(loaded, name) is getattr(loaded.policy, name)
        assert nested_equal(getattr(loaded, name).state_dict(), getattr(model, name).state_dict()), name
    for name in OPTIMIZED_NETWORKS:
        saved_state = getattr(model, name).optimizer.state_dict()
        assert len(saved_state["state"]) > 0, "the optimizer never stepped: the comparison would be vacuous"
        loaded_network = getattr(loaded, name)
        assert nested_equal(loaded_network.optimizer.state_dict(), saved_state), name
        # ... and steps the loaded network's own parameters
        optimized = {id(param) for group in loaded_network.optimizer.param_groups for param in group["params"]}
        assert optimized == {id(param) for param in loaded_network.parameters()}


def test_load_with_env(tmp_path):
    model = make_model(seed=0)
    model.learn(200)
    model.save(tmp_path / "rfpg.zip")
    loaded = RFPG.load(tmp_path / "rfpg.zip", env=gym.make(ENV_ID))
    assert loaded.get_env() is not None
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.num_timesteps == 300
    assert loaded._n_updates > model._n_updates


NON_DEFAULT_ARGUMENTS = dict(
    learning_rate=5e-4,
    buffer_size=5_000,
    learning_starts=50,
    batch_size=16,
    tau=0.01,
    gamma=0.9,
    train_freq=(3, "step"),
    gradient_steps=2,
    exploration_rate=0.3,
    action_noise=NormalActionNoise(np.zeros(2), 0.1 * np.ones(2)),
    target_policy_noise=0.1,
    target_noise_clip=0.3,
    n_action_samples=4,
    policy_delay=3,
    horizon=3,
    actor_horizon=2,
    predict_with_target=True,
    target_batch_size=4,
    random_action_repeat=10,
    replay_buffer_class=CustomBuffer,
    # SB3 refuses optimize_memory_usage together with handle_timeout_termination
    replay_buffer_kwargs=dict(handle_timeout_termination=False),
    optimize_memory_usage=True,
    stats_window_size=10,
    tensorboard_log="set in the test",
    policy_kwargs=dict(net_arch=[8, 8], n_values=3, features_extractor_class=BoxNormalizeExtractor),
    verbose=1,
    seed=7,
    device="cpu",
)


def assert_has_arguments(model: RFPG, arguments: dict) -> None:
    for name, value in arguments.items():
        if name == "train_freq":
            assert model.train_freq == TrainFreq(value[0], TrainFrequencyUnit(value[1]))
        elif name == "device":
            assert model.device == th.device(value)
        elif name == "stats_window_size":
            assert model._stats_window_size == value
        elif name == "action_noise":
            assert isinstance(model.action_noise, NormalActionNoise)
            np.testing.assert_array_equal(model.action_noise._mu, value._mu)
            np.testing.assert_array_equal(model.action_noise._sigma, value._sigma)
        else:
            assert getattr(model, name) == value, name


def test_save_load_keeps_every_constructor_argument(tmp_path):
    arguments = {**NON_DEFAULT_ARGUMENTS, "tensorboard_log": str(tmp_path / "tb")}
    signature = inspect.signature(RFPG.__init__).parameters
    # A new constructor argument must be added here, with a non-default value (waypoints needs a goal task: its save
    # and load are in test_waypoints.py)
    assert set(arguments) == set(signature) - {"self", "policy", "env", "_init_setup_model", "waypoints"}
    for name, value in arguments.items():
        assert value is not signature[name].default and value != signature[name].default, name

    model = RFPG("MlpPolicy", ENV_ID, **arguments)
    assert_has_arguments(model, arguments)
    model.learn(100)
    model.save(tmp_path / "rfpg.zip")

    loaded = RFPG.load(tmp_path / "rfpg.zip", device="cpu")
    assert_has_arguments(loaded, arguments)
    # ... and they are used, not only stored
    assert isinstance(loaded.replay_buffer, CustomBuffer)
    assert loaded.replay_buffer.optimize_memory_usage and not loaded.replay_buffer.handle_timeout_termination
    assert loaded.replay_buffer.buffer_size == 5_000
    assert loaded.value_net.n_values == 3 and loaded.value_net(th.zeros((1, 2))).shape == (1, 3)
    assert loaded.actor.optimizer.param_groups[0]["lr"] == 5e-4
    assert loaded.policy.predict_with_target
    loaded.set_env(gym.make(ENV_ID))
    loaded.learn(50)
    assert loaded.ep_info_buffer.maxlen == 10


def test_save_load_replay_buffer_and_resume(tmp_path):
    # learning_starts > total steps: uniformly random actions, so special states are reached
    model = make_model(seed=0, learning_starts=1000)
    model.learn(200)
    model.save(tmp_path / "rfpg.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")

    loaded = RFPG.load(tmp_path / "rfpg.zip", env=gym.make(ENV_ID))
    assert loaded.replay_buffer.size() == 0
    loaded.load_replay_buffer(tmp_path / "buffer.pkl")
    buffer = loaded.replay_buffer
    assert isinstance(buffer, StateQuantityReplayBuffer) and buffer.pos == 200
    for field in ("observations", "next_observations", "actions", "dones", "timeouts", "state_quantities"):
        np.testing.assert_array_equal(getattr(buffer, field), getattr(model.replay_buffer, field))
    assert buffer.sample(8).state_quantities.shape == (8, 1)

    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.num_timesteps == 300 and buffer.pos == 300
    # The transitions added after loading carry their w: what add() writes is what sampling reads
    w_of = ContinuousFrozenLakeEnv(map_name="4x4").state_quantity
    new = slice(200, 300)
    expected = w_of(buffer.next_observations[new, 0])
    assert np.any(expected != 0), "no special state reached: the checks below would be vacuous"
    np.testing.assert_array_equal(buffer.state_quantities[new, 0], expected)
    np.testing.assert_array_equal(buffer._get_samples(np.arange(200, 300)).state_quantities.numpy()[:, 0], expected)


def test_resume_learning_continues_num_timesteps():
    model = make_model(seed=0)
    model.learn(200)
    n_updates = model._n_updates
    model.learn(100, reset_num_timesteps=False)
    assert model.num_timesteps == 300
    assert model._n_updates == n_updates + 50  # train_freq=2
    model.learn(100)
    assert model.num_timesteps == 100


def test_set_env():
    model = make_model(seed=0)
    model.learn(150)
    env = make_vec_env(ENV_ID, n_envs=1, seed=1)
    model.set_env(env)
    assert model.get_env() is env
    model.learn(100, reset_num_timesteps=False)
    assert model.num_timesteps == 250
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        model.set_env(gym.make("ContinuousFrozenLake8x8-v0"))


def test_get_set_parameters():
    model = make_model(seed=0)
    model.learn(200)
    parameters = deepcopy(model.get_parameters())
    assert set(parameters) == {"policy", "actor.optimizer", "value_net.optimizer", "predictor.optimizer"}
    observations = sample_observations()
    actions, _ = model.predict(observations, deterministic=True)

    model.learn(150, reset_num_timesteps=False)
    assert not nested_equal(model.get_parameters(), parameters)
    model.set_parameters(parameters, exact_match=True)
    assert nested_equal(model.get_parameters(), parameters)
    np.testing.assert_array_equal(model.predict(observations, deterministic=True)[0], actions)

    other = make_model(seed=1)
    other.set_parameters(parameters, exact_match=True)
    np.testing.assert_array_equal(other.predict(observations, deterministic=True)[0], actions)
