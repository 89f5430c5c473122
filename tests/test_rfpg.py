import csv
import inspect
import io
import math
import re
import warnings
import zipfile
from copy import deepcopy

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from gymnasium.wrappers import RescaleAction
from stable_baselines3 import DDPG, SAC, TD3
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
    EveryNTimesteps,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import get_device
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize
from torch import nn
from torch.nn.utils import parameters_to_vector

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg import RFPG, RFPGPolicy, StateQuantityReplayBuffer, StateQuantitySamples
from sb3_rfpg.policies import BoxNormalizeExtractor, EnsembleLinear, FourierFeaturesExtractor
from sb3_rfpg.rfpg import VALUE_TARGETS
from sb3_rfpg_envs import ContinuousFrozenLakeEnv

ENV_ID = "ContinuousFrozenLake-v0"
# "module:id" makes the subprocesses of SubprocVecEnv import the module that registers the id
SUBPROC_ENV_ID = "sb3_rfpg_envs:ContinuousFrozenLake-v0"
TINY = dict(policy_kwargs=dict(net_arch=[16, 16]), learning_starts=100, batch_size=32)
NETWORKS = ("actor", "actor_target", "value_net", "value_net_target", "predictor")
OPTIMIZED_NETWORKS = ("actor", "value_net", "predictor")


def make_model(env=ENV_ID, **kwargs) -> RFPG:
    if kwargs.get("value_target") == "sampled":
        # TD(0) on the sampled s' imagines nothing (refused with horizon > 1, see test_invalid_arguments)
        kwargs.setdefault("horizon", 1)
    return RFPG("MlpPolicy", env, **{**TINY, **kwargs})


def nested_equal(a, b) -> bool:
    """Bit-exact equality of (nested dicts / lists of) tensors, arrays and plain values."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(nested_equal(a[key], b[key]) for key in a)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(nested_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, th.Tensor):
        return isinstance(b, th.Tensor) and a.shape == b.shape and a.dtype == b.dtype and th.equal(a, b)
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b)
    return a == b


def read_progress_csv(path) -> list[dict[str, str]]:
    with open(path) as file_handler:
        return list(csv.DictReader(file_handler))


def sample_observations(n: int = 20, seed: int = 0) -> np.ndarray:
    space = gym.make(ENV_ID).observation_space
    space.seed(seed)
    return np.array([space.sample() for _ in range(n)])


class NoisyReward(gym.Wrapper):
    """Replaces the reward with noise from its own generator (so no global RNG is touched)."""

    def __init__(self, env: gym.Env, nan: bool = False):
        super().__init__(env)
        self.nan = nan
        self.rng = np.random.default_rng(12345)

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        reward = float("nan") if self.nan else float(self.rng.normal(scale=1000.0))
        return obs, reward, terminated, truncated, info


class StripStateQuantity(gym.Wrapper):
    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = {key: value for key, value in info.items() if key != "state_quantity"}
        return obs, reward, terminated, truncated, info


class DictObservation(gym.ObservationWrapper):
    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.observation_space = spaces.Dict({"position": env.observation_space})

    def observation(self, observation):
        return {"position": observation}


class CustomBuffer(StateQuantityReplayBuffer):
    pass


class CountCalls(BaseCallback):
    def _on_step(self) -> bool:
        return True


# ---------------------------------------------------------------------------------------------------------------------
# Learning runs
# ---------------------------------------------------------------------------------------------------------------------


def run_cases():
    for value_target in VALUE_TARGETS:
        # value_target="best" needs sampled actions (refused at construction, see test_invalid_arguments)
        for n_action_samples in (4,) if value_target == "best" else (0, 4):
            yield pytest.param(value_target, n_action_samples, id=f"{value_target}-{n_action_samples}")


@pytest.mark.parametrize("value_target, n_action_samples", list(run_cases()))
def test_run(value_target, n_action_samples):
    model = make_model(value_target=value_target, n_action_samples=n_action_samples, target_policy_noise=0.1, seed=0)
    model.learn(250)
    assert model.num_timesteps == 250
    # One gradient step per two env steps (train_freq=2) after the 100 warm-up steps
    assert model._n_updates == 75
    for name in NETWORKS:
        assert all(th.isfinite(param).all() for param in getattr(model, name).parameters()), name


@pytest.mark.parametrize("train_freq", [(2, "episode"), (4, "step")])
def test_train_freq(train_freq):
    model = make_model(train_freq=train_freq, gradient_steps=-1, seed=0)
    model.learn(250)
    assert model._n_updates > 0


def test_progress_bar():
    model = make_model(seed=0)
    model.learn(150, progress_bar=True)
    assert model.num_timesteps == 150


def test_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    model = make_model(tensorboard_log=str(tmp_path), seed=0)
    model.learn(300, log_interval=1)
    log_dir = tmp_path / "RFPG_1"
    assert list(log_dir.glob("events.out.tfevents.*"))
    accumulator = EventAccumulator(str(log_dir))
    accumulator.Reload()
    scalars = accumulator.Tags()["scalars"]
    for key in ("train/prediction_loss", "train/value_loss", "train/actor_loss", "rollout/exploration_rate"):
        assert key in scalars
    # STYLE.md habit 6: n_updates is excluded from tensorboard
    assert "train/n_updates" not in scalars


def test_logged_keys(tmp_path):
    model = make_model(seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(400, log_interval=1)
    rows = read_progress_csv(tmp_path / "progress.csv")
    for key in (
        "train/prediction_loss",
        "train/value_loss",
        "train/actor_loss",
        "train/special_loss",
        "train/n_updates",
        "rollout/exploration_rate",
    ):
        values = [float(row[key]) for row in rows if row.get(key)]
        assert values, f"{key} was never logged"
        assert all(math.isfinite(value) for value in values), key
    n_updates = [int(float(row["train/n_updates"])) for row in rows if row.get("train/n_updates")]
    assert 0 < max(n_updates) <= model._n_updates
    assert all(float(row["rollout/exploration_rate"]) == pytest.approx(0.1) for row in rows)


# ---------------------------------------------------------------------------------------------------------------------
# Callbacks
# ---------------------------------------------------------------------------------------------------------------------


def test_callbacks(tmp_path):
    eval_env = Monitor(gym.make(ENV_ID))
    eval_callback = EvalCallback(
        eval_env,
        eval_freq=100,
        n_eval_episodes=2,
        log_path=str(tmp_path / "eval"),
        best_model_save_path=str(tmp_path / "best"),
    )
    checkpoint_callback = CheckpointCallback(
        save_freq=100, save_path=str(tmp_path / "checkpoints"), name_prefix="rfpg", save_replay_buffer=True
    )
    counter = CountCalls()
    model = make_model(seed=0)
    every_50_steps = EveryNTimesteps(n_steps=50, callback=counter)
    model.learn(300, callback=CallbackList([eval_callback, checkpoint_callback, every_50_steps]))

    assert eval_callback.n_calls == 300
    assert (tmp_path / "eval" / "evaluations.npz").is_file()
    assert (tmp_path / "best" / "best_model.zip").is_file()
    assert len(np.load(tmp_path / "eval" / "evaluations.npz")["timesteps"]) == 3
    for steps in (100, 200, 300):
        assert (tmp_path / "checkpoints" / f"rfpg_{steps}_steps.zip").is_file()
        assert (tmp_path / "checkpoints" / f"rfpg_replay_buffer_{steps}_steps.pkl").is_file()
    assert counter.n_calls == 6
    # A checkpoint is a model that loads
    RFPG.load(tmp_path / "checkpoints" / "rfpg_200_steps.zip")


def test_stop_training_on_reward_threshold():
    stop_callback = StopTrainingOnRewardThreshold(reward_threshold=-1e9)
    eval_env = Monitor(gym.make(ENV_ID))
    eval_callback = EvalCallback(eval_env, eval_freq=150, n_eval_episodes=1, callback_on_new_best=stop_callback)
    model = make_model(seed=0)
    model.learn(1000, callback=eval_callback)
    assert stop_callback.n_calls == 1
    assert model.num_timesteps == 150


# ---------------------------------------------------------------------------------------------------------------------
# Vectorised and wrapped envs
# ---------------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_vec_env(vec_env_cls):
    env = make_vec_env(SUBPROC_ENV_ID, n_envs=2, seed=0, vec_env_cls=vec_env_cls)
    try:
        model = make_model(env, seed=0)
        model.learn(300)
        assert model.num_timesteps == 300
        assert model.replay_buffer.n_envs == 2
        assert model.replay_buffer.pos == 150
        assert model._n_updates > 0
    finally:
        env.close()


def test_vec_normalize():
    env = VecNormalize(make_vec_env(ENV_ID, n_envs=1, seed=0), norm_obs=True, norm_reward=False)
    model = make_model(env, seed=0)
    model.learn(300)
    assert model.get_vec_normalize_env() is env
    assert env.obs_rms.count > 300
    # The buffer keeps raw observations and samples them normalised
    raw = model.replay_buffer.observations[: model.replay_buffer.pos, 0]
    assert env.observation_space.contains(raw.max(axis=0)) and env.observation_space.contains(raw.min(axis=0))
    data = model.replay_buffer._get_samples(np.arange(10), env=env)
    np.testing.assert_allclose(data.observations.numpy(), env.normalize_obs(raw[:10]), rtol=1e-6)


def test_monitor(tmp_path):
    env = Monitor(gym.make(ENV_ID), filename=str(tmp_path / "run"))
    model = make_model(env, seed=0)
    model.learn(300)
    assert len(model.ep_info_buffer) > 0
    with open(tmp_path / "run.monitor.csv") as file_handler:
        lines = file_handler.read().splitlines()
    # A JSON header, the column names, then one line per episode
    assert len(lines) - 2 == model._episode_num


# ---------------------------------------------------------------------------------------------------------------------
# Save / load
# ---------------------------------------------------------------------------------------------------------------------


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
    value_target="sampled",
    target_policy_noise=0.1,
    target_noise_clip=0.3,
    n_action_samples=4,
    improvement_coef=0.5,
    improvement_batch_size=8,
    policy_delay=3,
    # value_target="sampled" imagines nothing
    horizon=1,
    target_batch_size=4,
    random_action_repeat=10,
    outcome_bound=False,
    residual_noise=False,
    explore_until_outcome=False,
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
    # A new constructor argument must be added here, with a non-default value
    assert set(arguments) == set(signature) - {"self", "policy", "env", "_init_setup_model"}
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


@pytest.mark.parametrize("value_target", VALUE_TARGETS)
def test_deterministic_training(value_target):
    def train(seed):
        model = make_model(seed=seed, value_target=value_target, n_action_samples=4)
        model.learn(250)
        return model.get_parameters()

    parameters = train(0)
    assert nested_equal(train(0), parameters)
    assert not nested_equal(train(1), parameters)


def test_device_auto():
    model = make_model(device="auto", seed=0)
    assert model.device == get_device("auto")
    assert all(param.device.type == model.device.type for param in model.policy.parameters())
    model.learn(150)


# ---------------------------------------------------------------------------------------------------------------------
# Reward-free for real
# ---------------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("nan", [False, True])
@pytest.mark.parametrize("vec_normalize", [False, True])
def test_reward_is_never_read(nan, vec_normalize):
    def train(wrap):
        # The wrapper goes inside Monitor, as a reward-reporting env would be
        env = make_vec_env(lambda: wrap(gym.make(ENV_ID)), n_envs=1, seed=0)
        if vec_normalize:
            # A normalised reward must not leak in either
            env = VecNormalize(env, norm_obs=False, norm_reward=True)
        model = make_model(env, seed=0)
        model.learn(300)
        return model

    plain = train(lambda env: env)
    noisy = train(lambda env: NoisyReward(env, nan=nan))
    assert nested_equal(noisy.get_parameters(), plain.get_parameters())
    for field in ("observations", "actions", "next_observations", "state_quantities"):
        np.testing.assert_array_equal(getattr(noisy.replay_buffer, field), getattr(plain.replay_buffer, field))
    # The noise did reach the env's reward (NaN != anything)
    assert noisy.ep_info_buffer[0]["r"] != plain.ep_info_buffer[0]["r"]


# ---------------------------------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------------------------------


def test_discrete_action_space_refused():
    with pytest.raises(AssertionError, match=r"The algorithm only supports .*Box.* as action spaces but Discrete"):
        make_model("CartPole-v1")


def test_dict_observation_space_refused():
    env = DictObservation(gym.make(ENV_ID))
    with pytest.raises(NotImplementedError, match=r"Box observation spaces only.*FlattenObservation"):
        RFPG(RFPGPolicy, env, **TINY)


def test_dict_observation_space_refused_with_policy_name():
    env = DictObservation(gym.make(ENV_ID))
    with pytest.raises(NotImplementedError, match="FlattenObservation"):
        make_model(env)


@pytest.mark.parametrize(
    "make_env",
    [lambda: gym.make("MountainCarContinuous-v0"), lambda: StripStateQuantity(gym.make(ENV_ID))],
    ids=["MountainCarContinuous", "stripped"],
)
def test_missing_state_quantity_fails_at_first_step(make_env):
    model = make_model(make_env(), seed=0)
    with pytest.raises(ValueError, match=r"info\['state_quantity'\]"):
        model.learn(100)
    assert model.num_timesteps == 1
    assert model.replay_buffer.size() == 0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(value_target="bootstrapped"), "value_target"),
        (dict(replay_buffer_class=ReplayBuffer), "StateQuantityReplayBuffer"),
        (dict(value_target="best", n_action_samples=0), "n_action_samples"),
        (dict(policy_delay=0), "policy_delay"),
        (dict(horizon=0), "horizon"),
        (dict(value_target="sampled", horizon=3), "horizon=1"),
        (dict(target_batch_size=-1), "target_batch_size"),
        (dict(random_action_repeat=0), "random_action_repeat"),
        (dict(n_action_samples=4, improvement_batch_size=0), "improvement_batch_size"),
    ],
)
def test_invalid_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_model(**kwargs)


def test_corrupt_model_file(tmp_path):
    path = tmp_path / "garbage.zip"
    path.write_bytes(b"this is not a zip file" * 100)
    with pytest.raises(ValueError, match="wasn't a zip-file"):
        RFPG.load(path)

    model = make_model(seed=0)
    model.save(tmp_path / "rfpg.zip")
    data = (tmp_path / "rfpg.zip").read_bytes()
    # Cut short anywhere: a clear error that names the file, and the file is left as it was
    for fraction in (0.1, 0.5, 0.99):
        (tmp_path / "truncated.zip").write_bytes(data[: int(len(data) * fraction)])
        with pytest.raises(ValueError, match=r"truncated\.zip (is damaged|wasn't a zip-file).*Save or copy the model again"):
            RFPG.load(tmp_path / "truncated.zip")
        assert (tmp_path / "truncated.zip").read_bytes() == data[: int(len(data) * fraction)]

    # A valid archive with a garbled member: SB3 passes the decoding error through
    with zipfile.ZipFile(tmp_path / "rfpg.zip") as archive, zipfile.ZipFile(tmp_path / "bad_data.zip", "w") as out:
        for name in archive.namelist():
            out.writestr(name, b"\x00\xff garbage" if name == "data" else archive.read(name))
    with pytest.raises(UnicodeDecodeError):
        RFPG.load(tmp_path / "bad_data.zip")


def test_policy_kwargs_of_the_caller_are_left_as_they_are():
    # Under VecNormalize the networks get the normalised bounds, on a copy of the caller's dict
    policy_kwargs = dict(net_arch=[8])
    env = VecNormalize(make_vec_env(ENV_ID, n_envs=1, seed=0), norm_obs=True, norm_reward=False)
    model = RFPG("MlpPolicy", env, policy_kwargs=policy_kwargs, learning_starts=10)
    assert model.policy_kwargs["observation_bounds"] == (-env.clip_obs, env.clip_obs)
    assert policy_kwargs == dict(net_arch=[8])


def test_unbounded_observation_space_builds_without_warnings():
    # A MuJoCo-like Box: infinite bounds (left as they are by the networks' normalisation) next to finite ones
    class Unbounded(gym.ObservationWrapper):
        def __init__(self, env):
            super().__init__(env)
            low, high = np.array([-np.inf, 0.0], dtype=np.float32), np.array([np.inf, 4.0], dtype=np.float32)
            self.observation_space = spaces.Box(low, high, dtype=np.float32)

        def observation(self, observation):
            return observation

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kwargs = dict(features_extractor_class=BoxNormalizeExtractor)
        model = make_model(Unbounded(gym.make(ENV_ID)), seed=0, policy_kwargs=kwargs)
    extractor = model.actor.features_extractor
    th.testing.assert_close(extractor.centre, th.tensor([0.0, 2.0]))
    th.testing.assert_close(extractor.half_width, th.tensor([1.0, 2.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The default extractor: Fourier features
        fourier = make_model(Unbounded(gym.make(ENV_ID)), seed=0).actor.features_extractor
    assert isinstance(fourier, FourierFeaturesExtractor)
    assert th.all(fourier.frequencies[0] == 0) and th.all(fourier.frequencies[1] > 0)  # no sines where unbounded


@pytest.mark.parametrize("algorithm", [DDPG, TD3, SAC])
def test_model_of_another_algorithm(tmp_path, algorithm):
    algorithm("MlpPolicy", ENV_ID, learning_starts=10, policy_kwargs=dict(net_arch=[8])).save(tmp_path / "other.zip")
    before = (tmp_path / "other.zip").read_bytes()
    name = algorithm.__name__
    hint = f"{name} model: stable_baselines3.{name}.load reads it" if name != "SAC" else "stable_baselines3.sac.policies"
    with pytest.raises(ValueError, match=rf"other\.zip is not an RFPG model\. It holds .*{re.escape(hint)}"):
        RFPG.load(tmp_path / "other.zip")
    assert (tmp_path / "other.zip").read_bytes() == before


def test_model_of_an_older_version(tmp_path):
    # A model saved by sb3-rfpg 0.2 has no end-of-episode model in its prediction network
    make_model(seed=0).save(tmp_path / "rfpg.zip")
    with zipfile.ZipFile(tmp_path / "rfpg.zip") as archive, zipfile.ZipFile(tmp_path / "old.zip", "w") as out:
        for name in archive.namelist():
            data = archive.read(name)
            if name == "policy.pth":
                state = th.load(io.BytesIO(data), weights_only=True)
                buffer = io.BytesIO()
                th.save({key: value for key, value in state.items() if ".special_net." not in key}, buffer)
                data = buffer.getvalue()
            out.writestr(name, data)
    before = (tmp_path / "old.zip").read_bytes()
    with pytest.raises(RuntimeError, match=r"saved by sb3-rfpg 0\.2 or older.*sb3-rfpg<0\.3"):
        RFPG.load(tmp_path / "old.zip")
    assert (tmp_path / "old.zip").read_bytes() == before


# ---------------------------------------------------------------------------------------------------------------------
# Exploration
# ---------------------------------------------------------------------------------------------------------------------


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
        exploration_rate=exploration_rate,
        random_action_repeat=random_action_repeat,
        explore_until_outcome=explore_until_outcome,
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
        exploration_rate=schedule,
        random_action_repeat=1,
        explore_until_outcome=False,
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
    loaded = RFPG.load(tmp_path / "rfpg.zip")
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


# ---------------------------------------------------------------------------------------------------------------------
# Signature (STYLE.md habit 1 and "habits not to take" 1)
# ---------------------------------------------------------------------------------------------------------------------

# Set by RFPG itself, not forwarded
NOT_FORWARDED = {
    "self",
    "sde_support",
    "supported_action_spaces",
    "support_multi_env",
    "use_sde",
    "sde_sample_freq",
    "use_sde_at_warmup",
    "n_steps",
    "monitor_wrapper",
}
# Defaults RFPG changes on purpose (the parent's train_freq is (1, "step"))
DIFFERENT_DEFAULTS = {"learning_rate": 1e-3, "learning_starts": 1000, "train_freq": 2}


def test_signature_forwards_parent_arguments():
    parent = inspect.signature(OffPolicyAlgorithm.__init__).parameters
    ours = inspect.signature(RFPG.__init__).parameters
    assert set(DIFFERENT_DEFAULTS) <= set(parent)
    for name, param in parent.items():
        if name in NOT_FORWARDED:
            continue
        assert name in ours, f"RFPG.__init__ drops the parent argument {name!r}"
        expected = DIFFERENT_DEFAULTS.get(name, param.default)
        assert ours[name].default == expected, f"{name}: default {ours[name].default!r}, expected {expected!r}"
        if name in DIFFERENT_DEFAULTS:
            assert param.default != expected, f"{name} no longer differs from the parent: remove it from DIFFERENT_DEFAULTS"


@pytest.mark.parametrize("value_target", VALUE_TARGETS)
def test_docstring_documents_every_value_target(value_target):
    documentation = RFPG.__doc__.split(":param value_target:")[1].split(":param")[0]
    assert f'``"{value_target}"``' in documentation


def test_docstring_documents_every_argument():
    for name in inspect.signature(RFPG.__init__).parameters:
        if name != "self":
            assert f":param {name}:" in RFPG.__doc__, name
    for name in inspect.signature(RFPGPolicy.__init__).parameters:
        if name != "self":
            assert f":param {name}:" in RFPGPolicy.__doc__, name


# ---------------------------------------------------------------------------------------------------------------------
# Policy
# ---------------------------------------------------------------------------------------------------------------------


def layer_sizes(network: nn.Module) -> list[int]:
    """Output sizes of the linear layers; each value network of an ensemble counts once per member."""
    sizes: list[list[int]] = [[]]
    for module in network.modules():
        if isinstance(module, nn.Linear):
            sizes[0].append(module.out_features)
        elif isinstance(module, EnsembleLinear):
            n_members, _, out_features = module.weight.shape
            sizes += [[] for _ in range(n_members + 1 - len(sizes))]
            for member in range(n_members):
                sizes[member + 1].append(out_features)
    return [size for member_sizes in sizes for size in member_sizes]


def test_net_arch_list():
    model = make_model(policy_kwargs=dict(net_arch=[16, 8]))
    # Hidden layers, then the output: an action (2), one value per head, a predicted observation (2)
    assert layer_sizes(model.actor) == layer_sizes(model.actor_target) == [16, 8, 2]
    assert layer_sizes(model.value_net) == layer_sizes(model.value_net_target) == [16, 8, 1, 16, 8, 1]
    # P: the predicted change of the observation (2), then the end-of-episode model Ŵ (1 logit)
    assert layer_sizes(model.predictor) == [16, 8, 2, 16, 8, 1]


def test_net_arch_dict():
    model = make_model(policy_kwargs=dict(net_arch=dict(pi=[8], vf=[12, 12], pn=[20, 20, 20]), n_values=3))
    assert layer_sizes(model.actor) == layer_sizes(model.actor_target) == [8, 2]
    assert layer_sizes(model.value_net) == layer_sizes(model.value_net_target) == [12, 12, 1] * 3
    assert layer_sizes(model.predictor) == [20, 20, 20, 2, 20, 20, 20, 1]
    model.learn(150)


def test_net_arch_unknown_key():
    with pytest.raises(ValueError, match=r"Unknown net_arch keys \['qf'\]"):
        make_model(policy_kwargs=dict(net_arch=dict(pi=[8], qf=[8])))


@pytest.mark.parametrize("vec_normalize", [False, True])
def test_perfect_predictor_reproduces_next_observation(vec_normalize):
    # eq. 7 regresses P(s, a) onto s': a prediction network whose delta is the label must give back s'
    env = make_vec_env(ENV_ID, n_envs=1, seed=0, env_kwargs=dict(start="random"))
    if vec_normalize:
        env = VecNormalize(env, norm_obs=True, norm_reward=False)
    model = make_model(env, seed=0, learning_starts=300)
    model.learn(300)
    data = model.replay_buffer.sample(256, env=model.get_vec_normalize_env())
    predictor = model.predictor
    predictor.predict_delta = lambda obs, actions: predictor.delta_target(obs, data.next_observations)
    with th.no_grad():
        predicted = predictor(data.observations, data.actions)
    th.testing.assert_close(predicted, data.next_observations)


def test_fused_adam_by_default(tmp_path):
    model = make_model(seed=0)
    optimizers = [model.actor.optimizer, model.value_net.optimizer, model.predictor.optimizer]
    assert all(isinstance(optimizer, th.optim.Adam) and optimizer.defaults["fused"] for optimizer in optimizers)
    model.learn(100)
    model.save(tmp_path / "rfpg.zip")
    assert RFPG.load(tmp_path / "rfpg.zip").value_net.optimizer.param_groups[0]["fused"]
    # The user's optimizer_kwargs are used as given, and another optimizer gets no Adam-only argument
    model = make_model(seed=0, policy_kwargs=dict(optimizer_kwargs=dict(eps=1e-5)))
    assert not model.actor.optimizer.defaults["fused"] and model.actor.optimizer.defaults["eps"] == 1e-5
    model = make_model(seed=0, policy_kwargs=dict(optimizer_class=th.optim.SGD))
    assert "fused" not in model.policy.optimizer_kwargs


@pytest.mark.parametrize("policy_delay", [1, 2, 3])
def test_policy_delay(policy_delay):
    # P and G learn at every gradient step; A, A-target and G-target at every policy_delay-th one (Algorithm 1: 1)
    model = make_model(seed=0, policy_delay=policy_delay)
    model.learn(150)  # 100 random steps, then 50 gradient steps

    def parameters() -> dict[str, th.Tensor]:
        return {name: parameters_to_vector(getattr(model, name).parameters()).detach().clone() for name in NETWORKS}

    for _ in range(2 * policy_delay):
        before = parameters()
        model.train(gradient_steps=1, batch_size=32)
        after = parameters()
        changed = {name: not th.equal(before[name], after[name]) for name in NETWORKS}
        policy_step = model._n_updates % policy_delay == 0
        assert changed == {
            "actor": policy_step,
            "actor_target": policy_step,
            "value_net": True,
            "value_net_target": policy_step,
            "predictor": True,
        }


# ---------------------------------------------------------------------------------------------------------------------
# Imagined value targets (horizon > 1) and the learned end of episode Ŵ
# ---------------------------------------------------------------------------------------------------------------------


def hand_set_model(horizon: int, special_probs: tuple[float, ...]) -> tuple[RFPG, th.Tensor]:
    """
    RFPG on a hand-set corridor: P moves x one cell right (x -> x + 1), the step from x ends the episode with
    probability special_probs[x], and G-target(x) = x / 10 (the minimum of heads x / 10 and x / 10 + 1).
    """
    model = make_model(horizon=horizon, gamma=0.5, target_policy_noise=0.0, seed=0)
    step = th.tensor([1.0, 0.0])
    probs = th.tensor(special_probs)

    def forward(obs, actions, noise=None):
        # The noise is in P's delta units, which are cells here (half-widths of 1)
        return obs + step if noise is None else obs + step + noise

    def imagine(obs, actions, noise=None):
        return forward(obs, actions, noise), probs[obs[:, 0].long()].reshape(-1, 1)

    model.predictor.imagine = imagine
    model.predictor.forward = forward
    model.value_net_target.forward = lambda obs: th.stack([obs[:, 0] / 10, obs[:, 0] / 10 + 1], dim=1)
    return model, th.zeros((1, 2))


@pytest.mark.parametrize(
    "horizon, special_probs, expected",
    [
        # one step: gamma * G'(s_1)
        (1, (0.0,), 0.5 * 0.1),
        # three steps that never end: gamma^3 * G'(s_3)
        (3, (0.0, 0.0, 0.0), 0.125 * 0.3),
        # the first step surely ends the episode: gamma * G'(s_1), whatever follows
        (3, (1.0, 0.0, 0.0), 0.5 * 0.1),
        # ends at s_1 with 0.25, at s_2 with 0.75 * 0.5, lasts to s_3 with 0.75 * 0.5
        (3, (0.25, 0.5, 0.0), 0.5 * 0.25 * 0.1 + 0.25 * 0.375 * 0.2 + 0.125 * 0.375 * 0.3),
        # the last step's own end probability is not used: G'(s_H) is regressed to w at special states
        (2, (0.0, 1.0), 0.25 * 0.2),
    ],
)
def test_imagined_target_stops_at_special_states(horizon, special_probs, expected):
    model, observations = hand_set_model(horizon, special_probs)
    with th.no_grad():
        target = model._imagined_targets(observations)
    assert target.shape == (1, 1)
    assert target.item() == pytest.approx(expected)


@pytest.mark.parametrize(
    "horizon, residual, expected",
    [
        # one step that the residual takes one cell further: gamma * G'(s + 2)
        (1, 1.0, 0.5 * 0.2),
        # three steps of it: gamma^3 * G'(s + 6)
        (3, 1.0, 0.125 * 0.6),
        # a residual that cancels P's step: the imagined state stays at x = 0
        (3, -1.0, 0.0),
    ],
)
def test_imagined_target_adds_drawn_residuals(horizon, residual, expected):
    # Every imagined step draws a residual from the ones given; with a single one, every draw is that one
    model, observations = hand_set_model(horizon, (0.0,) * 8)
    residuals = th.tensor([[residual, 0.0]])
    with th.no_grad():
        assert model._imagined_targets(observations, residuals).item() == pytest.approx(expected)
        assert model._imagined_targets(observations).item() == pytest.approx(0.5**horizon * horizon / 10)


def test_residual_draws_are_rows_of_the_batch():
    residuals = th.arange(10.0).reshape(5, 2)
    draws = RFPG._draw(residuals, 1000)
    assert draws.shape == (1000, 2)
    # Each draw is one of the rows, and every row is drawn
    rows = {tuple(row.tolist()) for row in draws}
    assert rows == {tuple(row.tolist()) for row in residuals}
    assert RFPG._draw(None, 3) is None


def test_residual_noise_changes_the_update():
    # Switched off, no residual enters the value targets or the actor loss: the same seed then learns something else
    def value_net_after(residual_noise: bool) -> th.Tensor:
        model = make_model(seed=0, residual_noise=residual_noise)
        model.learn(150)
        return parameters_to_vector(model.value_net.parameters()).detach()

    assert not th.equal(value_net_after(True), value_net_after(False))


@pytest.mark.parametrize(
    "outcome_bound, steps_to_outcome, outcome, expected",
    [
        # The stored path reached a target 2 steps on: gamma^2 * 1 beats the imagined gamma * G'(s_1)
        (True, 2, 1.0, 0.25),
        # It reached a target 8 steps on: 0.5^8 is below the imagined target, which stays
        (True, 8, 1.0, 0.5 * 0.1),
        # A failure, or no known outcome: the imagined target stays
        (True, 1, -1.0, 0.5 * 0.1),
        (True, -1, 0.0, 0.5 * 0.1),
        # Switched off, the stored outcome is not read
        (False, 2, 1.0, 0.5 * 0.1),
    ],
)
def test_outcome_bound(outcome_bound, steps_to_outcome, outcome, expected):
    model, observations = hand_set_model(1, (0.0,))
    model.outcome_bound = outcome_bound
    replay_data = StateQuantitySamples(
        observations,
        th.zeros((1, 2)),
        observations,
        th.zeros((1, 1)),
        th.zeros((1, 1)),
        th.tensor([[steps_to_outcome]], dtype=th.int32),
        th.tensor([[outcome]]),
    )
    with th.no_grad():
        assert model._value_targets(replay_data).item() == pytest.approx(expected)


def test_improvement_batch_size():
    # The improvement term samples actions for the first improvement_batch_size states of each batch: the whole
    # batch is the same as None, fewer states change the actor's update
    def actor_after(**kwargs):
        model = make_model(seed=0, n_action_samples=4, policy_delay=1, **kwargs)
        model.learn(150)
        return parameters_to_vector(model.actor.parameters()).detach()

    whole_batch = actor_after(improvement_batch_size=None)
    assert th.equal(actor_after(improvement_batch_size=TINY["batch_size"]), whole_batch)
    assert not th.equal(actor_after(improvement_batch_size=4), whole_batch)


def test_special_state_model_learns_the_lake():
    # P's Ŵ(s, a) learns from the buffer which steps end the episode, with the benchmark's networks: on held-out
    # transitions it finds 81 % of the steps into a hole and all the steps into the goal, and keeps 97 % of the others
    # (with FourierFeaturesExtractor, the default since 0.6: 63 % of the steps into a hole; fewer false ends and more
    # missed holes). Measured on the observation mapped to [-1, 1], the networks' input before 0.6
    env = gym.make(ENV_ID, start="random")
    policy_kwargs = dict(net_arch=[64, 64], features_extractor_class=BoxNormalizeExtractor)
    kwargs = dict(policy_kwargs=policy_kwargs, batch_size=256, horizon=3)
    model = make_model(env, seed=0, learning_starts=4000, buffer_size=4000, **kwargs)
    model.learn(4000)  # uniformly random actions, no updates yet
    model.train(gradient_steps=2000, batch_size=256)
    held_out = make_model(env, seed=1, learning_starts=2000, buffer_size=2000)
    held_out.learn(2000)
    data = held_out.replay_buffer.sample(2000)
    with th.no_grad():
        predicted = (model.predictor.predict_special_logit(data.observations, data.actions) > 0).squeeze(1)
    w, done = data.state_quantities.squeeze(1), data.dones.squeeze(1) > 0
    assert (w < 0).sum() >= 20 and (w > 0).sum() >= 5  # holes and the goal are in the held-out data
    assert predicted[w < 0].float().mean() >= 0.75
    assert predicted[w > 0].float().mean() >= 0.9
    assert (~predicted[(w == 0) & ~done]).float().mean() >= 0.9


@pytest.mark.parametrize("value_target", ["predicted", "best"])
def test_horizon_runs_and_is_deterministic(value_target):
    def train(seed):
        model = make_model(seed=seed, horizon=3, value_target=value_target, n_action_samples=4)
        model.learn(250)
        return model

    model = train(0)
    assert nested_equal(train(0).get_parameters(), model.get_parameters())
    assert all(th.isfinite(param).all() for param in model.predictor.special_net.parameters())


def test_fourier_features_extractor(tmp_path):
    space = spaces.Box(0.0, 4.0, shape=(2,), dtype=np.float32)
    extractor = FourierFeaturesExtractor(space, n_frequencies=2)
    assert extractor.features_dim == 2 * (1 + 2 * 2)
    # (1, 3) in the lake's units is x = (-0.5, 0.5): then sin(pi x), sin(2 pi x) per coordinate, and the cosines
    features = extractor(th.tensor([[1.0, 3.0]]))[0].numpy()
    x = np.array([-0.5, 0.5])
    angles = np.pi * np.stack([x, 2 * x], axis=1).ravel()
    np.testing.assert_allclose(features, np.concatenate([x, np.sin(angles), np.cos(angles)]), atol=1e-6)
    with pytest.raises(ValueError, match="n_frequencies"):
        FourierFeaturesExtractor(space, n_frequencies=0)
    # An unbounded coordinate gets no sines (sin 0, cos 0), a bounded one does
    half_bounded = spaces.Box(np.array([0.0, -np.inf]), np.array([4.0, np.inf]), dtype=np.float32)
    features = FourierFeaturesExtractor(half_bounded, n_frequencies=1)(th.tensor([[1.0, 5.0]]))[0].numpy()
    np.testing.assert_allclose(features, [-0.5, 5.0, np.sin(-np.pi / 2), 0.0, np.cos(-np.pi / 2), 1.0], atol=1e-6)
    # Every network of RFPG takes it, and the model learns, saves and loads with it
    kwargs = dict(features_extractor_class=FourierFeaturesExtractor, features_extractor_kwargs=dict(n_frequencies=3))
    model = make_model(policy_kwargs=dict(net_arch=[16, 16], **kwargs), seed=0)
    model.learn(150)
    assert model.value_net.features_extractor.features_dim == 14
    model.save(tmp_path / "fourier")
    loaded = RFPG.load(tmp_path / "fourier")
    observations = np.random.default_rng(0).uniform(0, 4, size=(8, 2)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )


def test_model_of_version_0_4_loads_with_its_own_extractor(tmp_path):
    # 0.4 saved policy_kwargs without a features extractor, and its networks normalised the observation only
    model = make_model(policy_kwargs=dict(net_arch=[8], features_extractor_class=BoxNormalizeExtractor), seed=0)
    model.learn(150)
    del model.policy_kwargs["features_extractor_class"]
    model.save(tmp_path / "v0.4")
    loaded = RFPG.load(tmp_path / "v0.4")
    assert isinstance(loaded.actor.features_extractor, BoxNormalizeExtractor)
    observations = np.random.default_rng(0).uniform(0, 4, size=(8, 2)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )


def test_model_of_an_older_version_goes_on_learning_as_it_did(tmp_path):
    # 0.6 saved no explore_until_outcome (nor whether an outcome was seen), 0.5 no residual_noise and 0.4 no
    # outcome_bound: all were off then, and stay off for such a model
    model = make_model(seed=0)
    model.learn(150)
    model.save(tmp_path / "v0.6")
    for name in ("outcome_bound", "residual_noise", "explore_until_outcome", "_outcome_known"):
        delattr(model, name)
    model.save(tmp_path / "v0.4")
    loaded = RFPG.load(tmp_path / "v0.4", env=gym.make(ENV_ID))
    assert loaded.outcome_bound is False and loaded.residual_noise is False and loaded.explore_until_outcome is False
    assert loaded.current_exploration_rate == pytest.approx(0.1)
    loaded.learn(50)
    # A model saved with the settings keeps them, and load's keyword arguments still come first
    assert RFPG.load(tmp_path / "v0.6").residual_noise is True
    assert RFPG.load(tmp_path / "v0.4", residual_noise=True).residual_noise is True


def test_model_of_0_7_keeps_a_gradient_step_per_env_step(tmp_path):
    # 0.8's default is one gradient step per two env steps; a model trained with 0.7's one per step (saved with it,
    # as every model saves its train_freq) goes on with one per step
    assert make_model().train_freq == TrainFreq(2, TrainFrequencyUnit.STEP)
    make_model(train_freq=1, seed=0).save(tmp_path / "v0.7")
    loaded = RFPG.load(tmp_path / "v0.7", env=gym.make(ENV_ID))
    assert loaded.train_freq == TrainFreq(1, TrainFrequencyUnit.STEP)
    loaded.learn(TINY["learning_starts"] + 10)
    assert loaded._n_updates == 10
