import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import ENV_ID, NETWORKS, SUBPROC_ENV_ID, make_model, nested_equal, read_progress_csv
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
from stable_baselines3.common.utils import get_device
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

from sb3_rfpg import RFPG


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


class CountCalls(BaseCallback):
    def _on_step(self) -> bool:
        return True


@pytest.mark.parametrize("horizon", [1, 3])
@pytest.mark.parametrize("n_action_samples", [0, 4])
def test_run(horizon, n_action_samples):
    model = make_model(horizon=horizon, n_action_samples=n_action_samples, target_policy_noise=0.1, seed=0)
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
    # n_updates is excluded from tensorboard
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


def test_deterministic_training():
    def train(seed):
        model = make_model(seed=seed, n_action_samples=4)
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
