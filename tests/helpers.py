"""A tiny RFPG on the 4x4 lake, and the comparisons the tests of RFPG share."""

import csv

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rfpg_envs  # noqa: F401  (registers the environment ids)
from sb3_rfpg import RFPG

ENV_ID = "ContinuousFrozenLake-v0"
# "module:id" makes the subprocesses of SubprocVecEnv import the module that registers the id
SUBPROC_ENV_ID = "sb3_rfpg_envs:ContinuousFrozenLake-v0"
TINY = dict(policy_kwargs=dict(net_arch=[16, 16]), learning_starts=100, batch_size=32)
NETWORKS = ("actor", "actor_target", "value_net", "value_net_target", "predictor")
OPTIMIZED_NETWORKS = ("actor", "value_net", "predictor")


def make_model(env=ENV_ID, algorithm: type[RFPG] = RFPG, **kwargs) -> RFPG:
    return algorithm("MlpPolicy", env, **{**TINY, **kwargs})


def with_readings(**readings) -> type[RFPG]:
    """RFPG with some of its fixed readings of the paper (its class attributes) switched, as an ablation does."""
    unknown = set(readings) - {"outcome_bound", "residual_noise", "explore_until_outcome", "imagined_goal_w"}
    unknown -= {"improvement_batch_size", "improvement_coef"}
    assert not unknown, f"not a reading of RFPG: {unknown}"
    return type("RFPGWithReadings", (RFPG,), readings)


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
