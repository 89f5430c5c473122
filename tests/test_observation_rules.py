"""How RFPG's networks see an observation, picked from its space: bounds, running statistics or VecNormalize."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from helpers import ENV_ID, make_model
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from sb3_rfpg import RFPG
from sb3_rfpg.features import CLIP_STANDARDIZED, BoxNormalizeExtractor, GoalLayout, bounded_coordinates

# Cart position and pole angle are bounded; both velocities are not
CARTPOLE = "RewardFreeCartPoleContinuous-v1"


def test_bounded_coordinates():
    space = spaces.Box(np.array([0.0, -np.inf, -1.0, 2.0], np.float32), np.array([1.0, 0.0, np.inf, 2.0], np.float32))
    assert bounded_coordinates(space).tolist() == [True, False, False, False]
    # Bounds that stand in for none, as float32's largest value, count as none, as do all beyond a half-width of 1e6
    largest = np.finfo(np.float32).max
    low, high = np.array([-largest, -1e10, -1e6, 0.0], np.float32), np.array([largest, 1e10, 1e6, 1e7 + 1], np.float32)
    space = spaces.Box(low, high, dtype=np.float32)
    assert bounded_coordinates(space).tolist() == [False, False, True, False]


def test_bounded_observations_keep_their_bounds_and_fourier_features(capsys):
    model = make_model(verbose=1)
    assert model.observation_statistics is None
    assert not model.policy.unbounded.any()
    extractor = model.actor.features_extractor
    assert extractor.features_dim == 2 * (1 + 2 * 4)
    assert th.equal(extractor.normalize.half_width, th.tensor([2.0, 2.0]))
    line = "RFPG: observations: 2 coordinates with finite bounds mapped to [-1, 1] with Fourier features (4 octaves)"
    assert line in capsys.readouterr().out.splitlines()


def test_unbounded_coordinates_are_standardised_by_running_statistics(capsys):
    model = make_model(CARTPOLE, verbose=1, seed=0)
    out = capsys.readouterr().out
    assert "2 unbounded standardised by the running statistics of the observations" in out
    assert model.policy.unbounded.tolist() == [False, True, False, True]
    model.learn(200)
    statistics = model.observation_statistics
    assert statistics is not None and statistics.count > 200
    std = th.as_tensor(np.sqrt(statistics.var + 1e-8), dtype=th.float32)
    mean = th.as_tensor(statistics.mean, dtype=th.float32)
    unbounded = model.policy.unbounded
    for module in model.policy.modules():
        if isinstance(module, BoxNormalizeExtractor):
            assert th.allclose(module.centre[unbounded], mean[unbounded])
            assert th.allclose(module.half_width[unbounded], std[unbounded])
            # The bounded ones keep the space's bounds: the cart position's half-width is 4.8
            assert module.half_width[0] == pytest.approx(4.8)
    # P measures the change of an unbounded coordinate in its standard deviations
    assert th.allclose(model.predictor.half_width[unbounded], std[unbounded])
    # A value far outside what was seen is clipped as VecNormalize clips
    far = th.tensor([[0.0, 1e6, 0.0, -1e6]])
    features = model.value_net.features_extractor.normalize(far)
    assert features[0, 1] == CLIP_STANDARDIZED and features[0, 3] == -CLIP_STANDARDIZED


def test_running_statistics_are_saved_and_loaded(tmp_path):
    model = make_model(CARTPOLE, seed=0)
    model.learn(200)
    model.save(tmp_path / "model")
    loaded = RFPG.load(tmp_path / "model")
    assert loaded.observation_statistics is not None
    assert loaded.observation_statistics.count == model.observation_statistics.count
    np.testing.assert_array_equal(loaded.observation_statistics.mean, model.observation_statistics.mean)
    observations = np.array([[0.1, 2.0, 0.05, -1.5]], dtype=np.float32)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )


def test_vec_normalize_observations_get_no_fourier_features(capsys):
    env = VecNormalize(make_vec_env(ENV_ID, n_envs=1, seed=0), norm_obs=True, norm_reward=False)
    model = make_model(env, verbose=1)
    assert model.actor.features_extractor.features_dim == 2
    assert model.observation_statistics is None
    assert "2 coordinates standardised by VecNormalize, clipped to [-10.0, 10.0]" in capsys.readouterr().out
    # An explicit choice stands
    model = make_model(env, policy_kwargs=dict(net_arch=[16], features_extractor_kwargs=dict(n_frequencies=2)))
    assert model.actor.features_extractor.features_dim == 2 * 5


def test_goal_statistics_are_pooled():
    box = spaces.Box(-np.inf, np.inf, (2,), np.float32)
    layout = GoalLayout(spaces.Dict(observation=box, achieved_goal=box, desired_goal=box))
    mean = np.array([5.0, 5.0, 0.0, 0.0, 2.0, 4.0])
    var = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 3.0])
    pooled_mean, pooled_var = layout.pool_goals(mean, var)
    np.testing.assert_allclose(pooled_mean, [5.0, 5.0, 1.0, 2.0, 1.0, 2.0])
    # The mixture of the two parts: the mean of the variances plus the spread of the means
    np.testing.assert_allclose(pooled_var, [1.0, 1.0, 2.0, 6.0, 2.0, 6.0])
    # The arguments are left as they were
    assert mean[2] == 0.0
