import re
import zipfile

import gymnasium as gym
import pytest
from gymnasium import spaces
from helpers import ENV_ID, TINY, make_model
from stable_baselines3 import DDPG, SAC, TD3
from stable_baselines3.common.buffers import ReplayBuffer

from sb3_rfpg import RFPG, RFPGPolicy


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


def test_discrete_action_space_refused():
    with pytest.raises(AssertionError, match=r"The algorithm only supports .*Box.* as action spaces but Discrete"):
        make_model("CartPole-v1")


def test_dict_observation_space_refused():
    env = DictObservation(gym.make(ENV_ID))
    # A Dict that is not a goal env's: its keys are not observation, achieved_goal and desired_goal
    with pytest.raises(
        NotImplementedError, match=r"Box observations and the Dict of a goal-conditioned env.*FlattenObservation"
    ):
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
        (dict(replay_buffer_class=ReplayBuffer), "StateQuantityReplayBuffer"),
        (dict(policy_delay=0), "policy_delay"),
        (dict(horizon=0), "horizon"),
        (dict(actor_horizon=0), "actor_horizon"),
        (dict(target_batch_size=-1), "target_batch_size"),
        (dict(random_action_repeat=0), "random_action_repeat"),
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


def test_model_with_other_network_shapes(tmp_path):
    # As a model saved by a version whose networks saw other features: a clear error, and the file stays as it was
    make_model(seed=0).save(tmp_path / "rfpg.zip")
    before = (tmp_path / "rfpg.zip").read_bytes()
    with pytest.raises(ValueError, match=r"rfpg\.zip have other shapes .* Load it with the version that saved it"):
        RFPG.load(tmp_path / "rfpg.zip", custom_objects={"policy_kwargs": {"net_arch": [8]}})
    assert (tmp_path / "rfpg.zip").read_bytes() == before


@pytest.mark.parametrize("algorithm", [DDPG, TD3, SAC])
def test_model_of_another_algorithm(tmp_path, algorithm):
    algorithm("MlpPolicy", ENV_ID, learning_starts=10, policy_kwargs=dict(net_arch=[8])).save(tmp_path / "other.zip")
    before = (tmp_path / "other.zip").read_bytes()
    name = algorithm.__name__
    hint = f"{name} model: stable_baselines3.{name}.load reads it" if name != "SAC" else "stable_baselines3.sac.policies"
    with pytest.raises(ValueError, match=rf"other\.zip is not an RFPG model\. It holds .*{re.escape(hint)}"):
        RFPG.load(tmp_path / "other.zip")
    assert (tmp_path / "other.zip").read_bytes() == before
