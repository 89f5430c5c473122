import itertools
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.td3 import policies as td3_policies
from torch import nn

from sb3_rfpg.features import (
    BoxNormalizeExtractor,
    FourierFeaturesExtractor,
    GoalLayout,
    bounded_coordinates,
    check_observation_space,
)
from sb3_rfpg.world_model import ObservationChangeModel, PredictionNet

NET_ARCH_KEYS = ("pi", "vf", "pn")


class Actor(td3_policies.Actor):
    """TD3's actor network A(s), which can also act on the features of s extracted beforehand (``RFPGPolicy.features``)."""

    def forward(self, obs: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        if features is None:
            features = self.extract_features(obs, self.features_extractor)
        return self.mu(features)


class EnsembleLinear(nn.Module):
    """
    ``n_members`` independent linear layers applied in one batched matrix product, initialised as ``nn.Linear``.

    :param n_members: number of independent layers
    :param in_features: size of each input sample
    :param out_features: size of each output sample
    """

    def __init__(self, n_members: int, in_features: int, out_features: int):
        super().__init__()
        bound = 1.0 / np.sqrt(in_features)
        self.weight = nn.Parameter(th.empty(n_members, in_features, out_features).uniform_(-bound, bound))
        self.bias = nn.Parameter(th.empty(n_members, 1, out_features).uniform_(-bound, bound))

    def forward(self, x: th.Tensor) -> th.Tensor:
        """:param x: shape (n_members, batch, in_features); :return: shape (n_members, batch, out_features)"""
        return th.baddbmm(self.bias, x, self.weight)


class ValueNet(BaseModel):
    """
    State-value network G(s) of eq. 5 and 6, as ``n_values`` independent MLPs evaluated together.

    The head is linear: the value targets are clipped to [-1, 1] instead (eq. 5), so that a saturated tanh
    cannot flatten G and take the actor's gradient away.

    :param observation_space: Observation space
    :param action_space: Action space (unused, kept for ``BaseModel``)
    :param net_arch: hidden layer sizes
    :param features_extractor: shared features extractor of all heads
    :param features_dim: number of features
    :param activation_fn: activation function
    :param normalize_images: whether to normalize images (unused for Box observations)
    :param n_values: number of value networks; their minimum is the target (clipped double learning, as in TD3)
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_values: int = 2,
    ):
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.n_values = n_values
        layers: list[nn.Module] = []
        sizes = [features_dim, *net_arch]
        for in_features, out_features in itertools.pairwise(sizes):
            layers += [EnsembleLinear(n_values, in_features, out_features), activation_fn()]
        layers.append(EnsembleLinear(n_values, sizes[-1], 1))
        self.value_networks = nn.Sequential(*layers)

    def forward(self, obs: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        """
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: the value of every network, shape (batch, n_values)
        """
        if features is None:
            features = self.extract_features(obs, self.features_extractor)
        values = self.value_networks(features.unsqueeze(0).expand(self.n_values, -1, -1))  # (n_values, batch, 1)
        return values.squeeze(-1).T


class RFPGPolicy(BasePolicy):
    """
    Policy class of RFPG: the action network A and its target, the state-value network G and its target,
    and the prediction network P.

    :param observation_space: Observation space: a Box, or the Dict of a goal-conditioned env (``observation``,
        ``achieved_goal``, ``desired_goal``), whose parts every network sees as one flat vector (``GoalLayout``); P
        predicts the next observation and achieved goal, and leaves the desired goal as it is
    :param action_space: Action space (a Box)
    :param lr_schedule: Learning rate schedule (could be constant)
    :param net_arch: hidden layer sizes of every network (a list), or one list per network in a dict
        with the keys ``pi`` (action network A), ``vf`` (value network G) and ``pn`` (prediction network P)
    :param activation_fn: Activation function
    :param features_extractor_class: Features extractor of every network; the default, ``FourierFeaturesExtractor``,
        maps each coordinate with finite bounds to [-1, 1] and adds its sines and cosines at 4 octaves, with which
        G draws sharper value edges (docs/algorithm.md, "Defaults"); ``BoxNormalizeExtractor`` is the mapping alone.
        A coordinate whose bounds are infinite is standardised instead (``standardize_unbounded``) and gets no sines
    :param features_extractor_kwargs: Keyword arguments to pass to the features extractor; under ``observation_bounds``
        (``VecNormalize``) the default is ``n_frequencies=0``: the octaves of the clip range draw no edge of the task
    :param normalize_images: Whether to normalize images or not, dividing by 255.0 (True by default)
    :param optimizer_class: The optimizer to use, ``th.optim.Adam`` by default
    :param optimizer_kwargs: Additional keyword arguments, excluding the learning rate, to pass to the optimizer
        (by default ``fused=True`` for Adam)
    :param n_values: Number of value heads in G; the value target takes their minimum
    :param observation_bounds: ``(low, high)`` of the observations the networks see, when they differ from the
        observation space's bounds (RFPG sets it to ``(-clip_obs, clip_obs)`` under ``VecNormalize``, whose
        observations are standardised already)
    :param predict_with_target: deterministic actions (``predict(obs, deterministic=True)``) come from A-target, the
        Polyak average of A, instead of A (RFPG sets it from its ``predict_with_target``); the others, with which RFPG
        trains, from A
    :param standardize_deltas: P predicts each coordinate's change in units of its standard deviation over the first
        transitions it is trained on (RFPG fits it before its first gradient step), not in the observation space's
        half-widths alone; for observations whose coordinates change on different scales
    """

    actor: Actor
    actor_target: Actor
    value_net: ValueNet
    value_net_target: ValueNet
    predictor: PredictionNet

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        features_extractor_class: type[BaseFeaturesExtractor] = FourierFeaturesExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_values: int = 2,
        observation_bounds: tuple[float, float] | None = None,
        predict_with_target: bool = False,
        standardize_deltas: bool = False,
    ):
        check_observation_space(observation_space)
        if optimizer_kwargs is None:
            optimizer_kwargs = {}
            # The fused Adam kernel steps all of a network's parameters at once: with small networks the optimizer
            # step dominates a gradient step, and this makes it about 15 % faster (docs/algorithm.md)
            if optimizer_class == th.optim.Adam:
                optimizer_kwargs["fused"] = True
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class,
            features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            squash_output=True,
            normalize_images=normalize_images,
        )
        if net_arch is None:
            net_arch = [64, 64]
        if isinstance(net_arch, dict):
            unknown = set(net_arch) - set(NET_ARCH_KEYS)
            if unknown:
                raise ValueError(f"Unknown net_arch keys {sorted(unknown)}: use 'pi' (A), 'vf' (G) and 'pn' (P)")
            self.arches = {key: list(net_arch.get(key, [64, 64])) for key in NET_ARCH_KEYS}
        else:
            self.arches = {key: list(net_arch) for key in NET_ARCH_KEYS}
        self.net_arch = net_arch
        self.activation_fn = activation_fn
        self.n_values = n_values
        self.observation_bounds = observation_bounds
        self.predict_with_target = predict_with_target
        self.standardize_deltas = standardize_deltas
        # The flat vector that the networks see, from a goal env's Dict
        self.goal_layout = GoalLayout(observation_space) if isinstance(observation_space, spaces.Dict) else None
        # Replaces the desired goal of flat goal-conditioned observations before an action, given whether it is
        # deterministic (RFPG's waypoints)
        self.goal_planner: Callable[[th.Tensor, bool], th.Tensor] | None = None
        flat_space = observation_space if self.goal_layout is None else self.goal_layout.flat_space
        # The space the networks normalise with and the prediction network clips to
        self.network_observation_space = flat_space
        if observation_bounds is not None:
            low, high = observation_bounds
            self.network_observation_space = spaces.Box(low, high, shape=flat_space.shape, dtype=np.float32)
            if features_extractor_class is FourierFeaturesExtractor:
                self.features_extractor_kwargs = {"n_frequencies": 0, **self.features_extractor_kwargs}
        # The coordinates with an infinite bound: the networks see them standardised (standardize_unbounded)
        self.unbounded = th.as_tensor(~bounded_coordinates(cast(spaces.Box, self.network_observation_space)))
        # Whether every network holds the same features extractor (features); set once A is built
        self.shares_features = False
        self._build(lr_schedule)

    def _build(self, lr_schedule: Schedule) -> None:
        self._build_networks()
        for network in self.trained_networks:
            network.optimizer = self.optimizer_class(
                network.parameters(),
                lr=lr_schedule(1),  # type: ignore[call-arg]
                **self.optimizer_kwargs,
            )
        # Target networks are always in eval mode
        for network in self.target_networks:
            network.set_training_mode(False)

    def _build_networks(self) -> None:
        # Algorithm 1 line 1: initialise A, P and G with random weights
        self.actor = self.make_actor()
        # An extractor without parameters is a fixed function of s: every network holds A's, and a gradient step
        # extracts the features of each state once for all of them (features)
        self.shares_features = not any(True for _ in self.actor.features_extractor.parameters())
        self.value_net = self.make_value_net()
        self.predictor = self.make_predictor()
        # Algorithm 1 line 2: the targets start as copies
        self.actor_target = self.make_actor()
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.value_net_target = self.make_value_net()
        self.value_net_target.load_state_dict(self.value_net.state_dict())

    @property
    def trained_networks(self) -> list[BaseModel]:
        """The networks with an optimizer of their own: A, G and P."""
        return [self.actor, self.value_net, self.predictor]

    @property
    def target_networks(self) -> list[BaseModel]:
        """The Polyak averages of trained networks: A-target and G-target."""
        return [self.actor_target, self.value_net_target]

    @th.no_grad()
    def features(self, observations: th.Tensor) -> th.Tensor | None:
        """
        The features of ``observations`` that every network sees, where they share their features extractor
        (``shares_features``); None where each network extracts its own. Without a gradient: for stored states and
        for imagined ones that no loss differentiates through.
        """
        if not self.shares_features:
            return None
        return self.actor.extract_features(observations, self.actor.features_extractor)

    def _net_kwargs(self, key: str) -> dict[str, Any]:
        if self.shares_features:
            features_extractor = self.actor.features_extractor
        else:
            space, kwargs = self.network_observation_space, self.features_extractor_kwargs
            features_extractor = self.features_extractor_class(space, **kwargs)
        return dict(
            observation_space=self.network_observation_space,
            action_space=self.action_space,
            net_arch=self.arches[key],
            features_extractor=features_extractor,
            features_dim=features_extractor.features_dim,
            activation_fn=self.activation_fn,
            normalize_images=self.normalize_images,
        )

    def make_actor(self) -> Actor:
        return Actor(**self._net_kwargs("pi")).to(self.device)

    def make_value_net(self) -> ValueNet:
        return ValueNet(**self._net_kwargs("vf"), n_values=self.n_values).to(self.device)

    def _predicted_mask(self) -> np.ndarray | None:
        """The coordinates that a step changes (a goal task's desired goal stays), None: all of them."""
        return None if self.goal_layout is None else self.goal_layout.predicted_mask()

    def make_predictor(self) -> PredictionNet:
        return PredictionNet(
            **self._net_kwargs("pn"), predicted_mask=self._predicted_mask(), standardize_deltas=self.standardize_deltas
        ).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dict(
                net_arch=self.net_arch,
                activation_fn=self.activation_fn,
                n_values=self.n_values,
                observation_bounds=self.observation_bounds,
                predict_with_target=self.predict_with_target,
                standardize_deltas=self.standardize_deltas,
                lr_schedule=self._dummy_schedule,  # not needed for loading the policy alone
                optimizer_class=self.optimizer_class,
                optimizer_kwargs=self.optimizer_kwargs,
                features_extractor_class=self.features_extractor_class,
                features_extractor_kwargs=self.features_extractor_kwargs,
            )
        )
        return data

    def forward(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(observation, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        # The action network is deterministic; exploration (eps-greedy, action noise) is added by the algorithm, which
        # acts with deterministic=False
        if isinstance(observation, dict):
            assert self.goal_layout is not None
            observation = self.goal_layout.flatten(observation)
            if self.goal_planner is not None:
                observation = self.goal_planner(observation, deterministic)
        actor = self.actor_target if deterministic and self.predict_with_target else self.actor
        return actor(observation)

    def flatten_observations(self, observations: np.ndarray | dict[str, np.ndarray], n_envs: int) -> np.ndarray:
        """One env step's observations as rows of the flat observation that the networks see, shape (n_envs, obs_dim)."""
        if isinstance(observations, dict):
            assert self.goal_layout is not None
            return self.goal_layout.flatten(observations)
        return np.asarray(observations).reshape(n_envs, -1)

    def describe_observations(self) -> str:
        """One line that says how the networks see the observation: the rule that each coordinate got."""
        n_unbounded = int(self.unbounded.sum())
        n_bounded = len(self.unbounded) - n_unbounded
        n_frequencies = self.features_extractor_kwargs.get("n_frequencies", 4)
        fourier = self.features_extractor_class is FourierFeaturesExtractor and n_frequencies > 0
        if self.observation_bounds is not None:
            low, high = self.observation_bounds
            parts = [f"{n_bounded} coordinates standardised by VecNormalize, clipped to [{low}, {high}]"]
        else:
            parts = [f"{n_bounded} coordinates with finite bounds mapped to [-1, 1]"] if n_bounded else []
        if fourier and n_bounded:
            parts[-1] += f" with Fourier features ({n_frequencies} octaves)"
        if n_unbounded:
            parts.append(f"{n_unbounded} unbounded standardised by the running statistics of the observations")
        return "observations: " + "; ".join(parts)

    @th.no_grad()
    def standardize_unbounded(self, statistics: RunningMeanStd) -> None:
        """
        Map each coordinate with an infinite bound to (s - mean) / std in every network's input, and measure its change
        in P's eq. 7 in units of std: the statistics of the observations seen so far (RFPG keeps them, as
        ``VecNormalize`` does), where a bounded coordinate uses its bounds. A goal-conditioned task's achieved and
        desired goals share their pooled statistics. No-op without such coordinates.

        :param statistics: the running mean and variance of each coordinate of the flat observation, shape (obs_dim,);
            only the unbounded coordinates' entries are used
        """
        mask = self.unbounded.to(self.device)
        if not mask.any():
            return
        mean, var = statistics.mean, statistics.var
        if self.goal_layout is not None:
            mean, var = self.goal_layout.pool_goals(mean, var)
        std = np.sqrt(var + 1e-8)
        centre = th.as_tensor(mean, dtype=th.float32, device=self.device)[mask]
        scale = th.as_tensor(std, dtype=th.float32, device=self.device)[mask]
        for module in self.modules():
            if isinstance(module, BoxNormalizeExtractor):
                module.centre[mask] = centre
                module.half_width[mask] = scale
            elif isinstance(module, ObservationChangeModel):
                module.half_width[mask] = scale

    def set_training_mode(self, mode: bool) -> None:
        # SB3 sets the mode at every rollout and every update. nn.Module.train walks each network's tree through
        # nn.Module.__setattr__, at about the cost of a small network's forward pass; the flags are set instead on a
        # list of the trained networks' modules, made once, as nn.Module.__init__ sets its own (object.__setattr__)
        networks = self.trained_networks
        if any(network.training != mode for network in networks):
            modules = self._mode_modules(networks)
            if modules is None:
                for network in networks:
                    network.set_training_mode(mode)
            else:
                for module in modules:
                    object.__setattr__(module, "training", mode)
        self.training = mode

    def _mode_modules(self, networks: list[BaseModel]) -> list[nn.Module] | None:
        """
        Every module of ``networks``, kept while they are the same networks; None where a module has a ``train()`` of
        its own, which must then be called.
        """
        key = tuple(id(network) for network in networks)
        if getattr(self, "_mode_modules_key", None) != key:
            modules = [module for network in networks for module in network.modules()]
            own_train = any(type(module).train is not nn.Module.train for module in modules)
            self._mode_modules_list = None if own_train else modules
            self._mode_modules_key = key
        return self._mode_modules_list


MlpPolicy = RFPGPolicy
MultiInputPolicy = RFPGPolicy
