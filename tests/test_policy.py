import copy
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from helpers import ENV_ID, NETWORKS, make_model, sample_observations
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn
from torch.nn.utils import parameters_to_vector

from sb3_rfpg import RFPG
from sb3_rfpg.features import BoxNormalizeExtractor, FourierFeaturesExtractor
from sb3_rfpg.policies import EnsembleLinear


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
    predictor.predict_delta = lambda obs, actions, features=None: predictor.delta_target(obs, data.next_observations)
    with th.no_grad():
        predicted = predictor(data.observations, data.actions)
    th.testing.assert_close(predicted, data.next_observations)


def test_standardized_deltas_are_fitted_before_the_first_gradient_step(tmp_path):
    # P's delta_scale is each coordinate's standard deviation of the change over the stored transitions, fitted once
    model = make_model(seed=0, learning_starts=300, policy_kwargs=dict(net_arch=[16, 16], standardize_deltas=True))
    predictor = model.predictor
    assert predictor.delta_scale is not None and th.equal(predictor.delta_scale, th.ones(2))
    model.learn(301)
    data = model.replay_buffer.sample(300)
    with th.no_grad():
        std = predictor.delta_target(data.observations, data.next_observations).std(dim=0)
    th.testing.assert_close(predictor.delta_scale, std, rtol=0.2, atol=0.0)
    fitted = predictor.delta_scale.clone()
    model.learn(200, reset_num_timesteps=False)
    assert th.equal(predictor.delta_scale, fitted)
    model.save(tmp_path / "model.zip")
    assert th.equal(RFPG.load(tmp_path / "model.zip").predictor.delta_scale, fitted)


def test_standardized_deltas_predict_in_the_same_units():
    # delta_net predicts in units of delta_scale; every prediction comes back in half-width units, and eq. 7 is the
    # squared error in standardised units
    model = make_model(seed=0, policy_kwargs=dict(net_arch=[16, 16], standardize_deltas=True))
    predictor = model.predictor
    assert predictor.delta_scale is not None
    predictor.delta_scale.copy_(th.tensor([0.1, 0.5]))
    observations = th.as_tensor(sample_observations(8))
    actions, next_observations = th.rand((8, 2)) * 2 - 1, th.as_tensor(sample_observations(8, seed=1))
    with th.no_grad():
        output = predictor.delta_net(predictor._inputs(observations, actions))
        th.testing.assert_close(predictor.predict_delta(observations, actions), output * predictor.delta_scale)
        candidates = predictor.predict_candidates(observations, actions.unsqueeze(1))
        th.testing.assert_close(candidates, predictor(observations, actions))
        loss, _, _ = predictor.loss(observations, actions, next_observations)
        target = predictor.delta_target(observations, next_observations) / predictor.delta_scale
        th.testing.assert_close(loss, ((output - target) ** 2).mean())


def test_half_width_deltas_by_default():
    # Without standardize_deltas P has no delta_scale: its state dict is that of a model saved without the option
    predictor = make_model(seed=0).predictor
    assert predictor.delta_scale is None and "delta_scale" not in predictor.state_dict()


@pytest.mark.parametrize("net_arch", [[16, 16], []])
def test_predicted_candidates_are_the_predictions_of_repeated_states(net_arch):
    # The policy-improvement term rates several actions per state: P's first layer splits into the state's part,
    # computed once per state, and the action's
    model = make_model(seed=0, policy_kwargs=dict(net_arch=net_arch))
    observations = th.as_tensor(sample_observations(8))
    candidates = th.rand((8, 5, 2)) * 2 - 1
    with th.no_grad():
        predicted = model.predictor.predict_candidates(observations, candidates)
        repeated = model.predictor(observations.repeat_interleave(5, dim=0), candidates.reshape(40, 2))
    assert predicted.shape == (40, *model.observation_space.shape)
    th.testing.assert_close(predicted, repeated)


@pytest.mark.parametrize("out_features", [1, 3])
def test_ensemble_linear_is_one_linear_layer_per_member(out_features):
    layer = EnsembleLinear(n_members=2, in_features=4, out_features=out_features)
    inputs = th.randn(2, 6, 4)
    expected = th.stack([inputs[k] @ layer.weight[k] + layer.bias[k] for k in range(2)])
    th.testing.assert_close(layer(inputs), expected)


def test_training_mode_reaches_every_network():
    model = make_model(seed=0)
    for mode in (False, True, True, False):
        model.policy.set_training_mode(mode)
        networks = (model.actor, model.value_net, model.predictor)
        assert all(module.training == mode for network in networks for module in network.modules())
    # The targets stay in eval mode
    assert not any(module.training for module in model.actor_target.modules())


class RecordsTrain(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.modes: list[bool] = []

    def train(self, mode: bool = True) -> "RecordsTrain":
        self.modes.append(mode)
        return super().train(mode)


def test_training_mode_calls_a_modules_own_train():
    model = make_model(seed=0)
    model.policy.set_training_mode(False)
    # A new network in the policy, one of whose modules has a train() of its own
    predictor = copy.deepcopy(model.policy.predictor)
    predictor.add_module("recorder", RecordsTrain())
    model.policy.predictor = predictor
    model.policy.set_training_mode(True)
    model.policy.set_training_mode(False)
    assert predictor.recorder.modes == [True, False]
    assert not any(module.training for module in predictor.modules())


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


@pytest.mark.parametrize("predict_with_target", [False, True])
def test_predict_with_target(predict_with_target):
    # Deterministic actions come from A-target where predict_with_target says so; training acts with A either way
    model = make_model(seed=0, predict_with_target=predict_with_target)
    model.learn(150)  # 50 gradient steps: A and A-target differ
    observations = sample_observations()
    with th.no_grad():
        actor, target = (
            model.policy.unscale_action(network(th.as_tensor(observations)).numpy())
            for network in (model.actor, model.actor_target)
        )
    assert not np.allclose(actor, target)
    deterministic, _ = model.predict(observations, deterministic=True)
    np.testing.assert_allclose(deterministic, target if predict_with_target else actor, atol=1e-6)
    # SB3's rollouts call predict(deterministic=False), which is A's action before exploration
    np.testing.assert_allclose(model.predict(observations, deterministic=False)[0], actor, atol=1e-6)


@pytest.mark.parametrize("start", ["fixed", "random"])
def test_predict_with_target_until_a_target_is_stored(start, tmp_path, capsys):
    # The default, None: A-target acts deterministically while the only outcomes stored are failures, A once a target is
    model = make_model(gym.make(ENV_ID, start=start), seed=0 if start == "fixed" else 1, verbose=1)
    assert model.predict_with_target is None and model.policy.predict_with_target
    capsys.readouterr()
    model.learn(300)
    assert model._outcome_known
    # With verbose=1 one line says when A takes over
    switches = [line for line in capsys.readouterr().out.splitlines() if "deterministic actions come from A now" in line]
    assert len(switches) == (start == "random")
    # From the fixed start these steps end in holes only; from random starts they reach the goal too
    assert model._target_known == (start == "random")
    assert model.policy.predict_with_target == (start == "fixed")
    observations = sample_observations()
    deployed = model.actor_target if start == "fixed" else model.actor
    with th.no_grad():
        expected = model.policy.unscale_action(deployed(th.as_tensor(observations)).numpy())
    np.testing.assert_allclose(model.predict(observations, deterministic=True)[0], expected, atol=1e-6)
    # A loaded model deploys the same actor
    model.save(tmp_path / "model.zip")
    loaded = RFPG.load(tmp_path / "model.zip")
    assert loaded.policy.predict_with_target == model.policy.predict_with_target
    np.testing.assert_allclose(loaded.predict(observations, deterministic=True)[0], expected, atol=1e-6)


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
    # Sines of the bounded coordinate alone: the observation and 2 * 4 octaves of its second coordinate
    assert fourier.features_dim == 2 + 2 * 4 and th.equal(fourier.bounded, th.tensor([1]))
    features = fourier(th.tensor([[100.0, 1.0], [-100.0, 1.0]]))
    th.testing.assert_close(features[0, 1:], features[1, 1:])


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
        FourierFeaturesExtractor(space, n_frequencies=-1)
    # No octave: the normalised observation alone, as BoxNormalizeExtractor
    np.testing.assert_allclose(FourierFeaturesExtractor(space, n_frequencies=0)(th.tensor([[1.0, 3.0]]))[0].numpy(), x)
    # An unbounded coordinate gets no sines, a bounded one does
    half_bounded = spaces.Box(np.array([0.0, -np.inf]), np.array([4.0, np.inf]), dtype=np.float32)
    extractor = FourierFeaturesExtractor(half_bounded, n_frequencies=1)
    assert extractor.features_dim == 4
    features = extractor(th.tensor([[1.0, 5.0]]))[0].numpy()
    np.testing.assert_allclose(features, [-0.5, 5.0, np.sin(-np.pi / 2), np.cos(-np.pi / 2)], atol=1e-6)
    # ... and none where no coordinate is bounded
    unbounded = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
    assert FourierFeaturesExtractor(unbounded).features_dim == 3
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


class LearnedFeatures(BaseFeaturesExtractor):
    """A features extractor with parameters of its own: one linear layer."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = 8):
        super().__init__(observation_space, features_dim)
        self.linear = nn.Linear(int(np.prod(observation_space.shape)), features_dim)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.relu(self.linear(observations))


def test_networks_share_a_features_extractor_without_parameters():
    model = make_model(seed=0)
    networks = [model.actor, model.actor_target, model.value_net, model.value_net_target, model.predictor]
    assert model.policy.shares_features
    assert len({id(network.features_extractor) for network in networks}) == 1
    observations = th.as_tensor(sample_observations(32))
    features = model.policy.features(observations)
    assert features is not None and features.shape == (32, model.actor.features_extractor.features_dim)
    # The shared features give the value targets of each network's own extraction, bit for bit
    th.manual_seed(0)
    with th.no_grad():
        shared = model.imagination.value_targets(observations, features=features)
    model.policy.shares_features = False
    assert model.policy.features(observations) is None
    th.manual_seed(0)
    with th.no_grad():
        own = model.imagination.value_targets(observations)
    assert th.equal(shared, own)


def test_networks_keep_their_own_features_extractor_with_parameters(tmp_path):
    model = make_model(policy_kwargs=dict(net_arch=[16, 16], features_extractor_class=LearnedFeatures), seed=0)
    networks = [model.actor, model.value_net, model.predictor]
    assert not model.policy.shares_features
    assert len({id(network.features_extractor) for network in networks}) == 3
    assert model.policy.features(th.zeros((1, 2))) is None
    before = parameters_to_vector(model.predictor.features_extractor.parameters()).clone()
    model.learn(150)
    # P's own extractor learns with eq. 7
    assert not th.equal(before, parameters_to_vector(model.predictor.features_extractor.parameters()))
    model.save(tmp_path / "learned_features")
    loaded = RFPG.load(tmp_path / "learned_features", custom_objects={"policy_kwargs": model.policy_kwargs})
    observations = sample_observations(8)
    np.testing.assert_array_equal(
        loaded.predict(observations, deterministic=True)[0], model.predict(observations, deterministic=True)[0]
    )
