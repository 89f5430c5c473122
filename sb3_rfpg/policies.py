import itertools
from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.td3.policies import Actor
from torch import nn
from torch.nn import functional as F

from sb3_rfpg.goals import GOAL_KEYS, GoalLayout, is_goal_space

NET_ARCH_KEYS = ("pi", "vf", "pn")
# Where the networks clip a standardised coordinate, in standard deviations (VecNormalize's clip_obs)
CLIP_STANDARDIZED = 10.0


def check_box_observation_space(observation_space: spaces.Space) -> None:
    """:raises NotImplementedError: RFPG's networks see a vector, so s must be a Box"""
    if not isinstance(observation_space, spaces.Box):
        raise NotImplementedError(
            f"RFPG's networks see Box observations, got {type(observation_space).__name__}: the prediction network "
            "predicts s' as a vector. Flatten Dict observations with gymnasium.wrappers.FlattenObservation."
        )


def check_observation_space(observation_space: spaces.Space) -> None:
    """:raises NotImplementedError: for spaces other than a Box or a ``GoalEnv``'s Dict of Boxes"""
    if isinstance(observation_space, spaces.Dict) and not is_goal_space(observation_space):
        raise NotImplementedError(
            f"RFPG supports Box observations and the Dict of a goal-conditioned env (the keys {GOAL_KEYS}, each a Box), "
            f"got a Dict with the keys {sorted(observation_space.spaces)}. Flatten other Dict observations with "
            "gymnasium.wrappers.FlattenObservation."
        )
    if not is_goal_space(observation_space):
        check_box_observation_space(observation_space)


def bounded_coordinates(observation_space: spaces.Box) -> np.ndarray:
    """Whether each coordinate of the flat observation has finite bounds, ``low < high``, shape (obs_dim,)."""
    low = np.asarray(observation_space.low, dtype=np.float64).ravel()
    high = np.asarray(observation_space.high, dtype=np.float64).ravel()
    return np.isfinite(low) & np.isfinite(high) & (high > low)


def _box_bounds(observation_space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """
    Centre and half-width of each observation coordinate; (0, 1) where a bound is infinite, until
    ``RFPGPolicy.standardize_unbounded`` sets them from the observations' statistics.
    """
    low = np.asarray(observation_space.low, dtype=np.float64).ravel()
    high = np.asarray(observation_space.high, dtype=np.float64).ravel()
    finite = bounded_coordinates(observation_space)
    # Only the finite coordinates enter the arithmetic: inf - inf would warn
    centre, half_width = np.zeros_like(low), np.ones_like(low)
    centre[finite] = (low[finite] + high[finite]) / 2.0
    half_width[finite] = (high[finite] - low[finite]) / 2.0
    return centre.astype(np.float32), half_width.astype(np.float32)


class BoxNormalizeExtractor(BaseFeaturesExtractor):
    """
    Flattens a Box observation and maps it to [-1, 1] with the space's bounds, where they are finite
    (coordinates with an infinite bound pass through unchanged).

    :param observation_space: a Box observation space
    """

    centre: th.Tensor
    half_width: th.Tensor

    def __init__(self, observation_space: spaces.Box) -> None:
        check_box_observation_space(observation_space)
        super().__init__(observation_space, int(np.prod(observation_space.shape)))
        centre, half_width = _box_bounds(observation_space)
        self.register_buffer("centre", th.as_tensor(centre))
        self.register_buffer("half_width", th.as_tensor(half_width))

    def forward(self, observations: th.Tensor) -> th.Tensor:
        # A bounded coordinate lies in [-1, 1]; a standardised one is clipped as VecNormalize clips
        normalized = (th.flatten(observations, start_dim=1) - self.centre) / self.half_width
        return normalized.clamp(-CLIP_STANDARDIZED, CLIP_STANDARDIZED)


class FourierFeaturesExtractor(BaseFeaturesExtractor):
    """
    The observation mapped to [-1, 1] as ``BoxNormalizeExtractor`` does, followed by its sines and cosines at
    octave frequencies: [x, sin(2^k pi x), cos(2^k pi x)] for k < ``n_frequencies`` (the positional encoding of NeRF,
    Mildenhall et al., 2020; Fourier features, Tancik et al., 2020). Small MLPs of such features can draw sharper edges
    than MLPs of x alone, such as a hole's rim beside a one-cell gap. A coordinate with an infinite bound is not in
    [-1, 1], so it gets no sines: its frequencies are 0 (constant features).

    :param observation_space: a Box observation space
    :param n_frequencies: number of octaves k; the features are (1 + 2 * n_frequencies) times the observation's size.
        0 gives the normalised observation alone, as ``BoxNormalizeExtractor``
    """

    frequencies: th.Tensor

    def __init__(self, observation_space: spaces.Box, n_frequencies: int = 4) -> None:
        if n_frequencies < 0:
            raise ValueError(f"n_frequencies must be a number of octaves >= 0, got {n_frequencies}")
        obs_dim = int(np.prod(observation_space.shape))
        super().__init__(observation_space, obs_dim * (1 + 2 * n_frequencies))
        self.normalize = BoxNormalizeExtractor(observation_space)
        bounded = th.as_tensor(bounded_coordinates(observation_space), dtype=th.float32)
        octaves = np.pi * 2.0 ** th.arange(n_frequencies, dtype=th.float32)
        self.register_buffer("frequencies", bounded.unsqueeze(1) * octaves)  # (obs_dim, n_frequencies)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        x = self.normalize(observations)
        angles = (x.unsqueeze(-1) * self.frequencies).flatten(start_dim=1)
        return th.cat([x, th.sin(angles), th.cos(angles)], dim=1)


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

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """:return: the value of every network, shape (batch, n_values)"""
        features = self.extract_features(obs, self.features_extractor)
        values = self.value_networks(features.unsqueeze(0).expand(self.n_values, -1, -1))  # (n_values, batch, 1)
        return values.squeeze(-1).T


class ObservationChangeModel(BaseModel):
    """
    Base of the models of a step's change of the observation, s' - s over the observation space's half-widths (the
    units of P's ``delta_net``, better conditioned than s' itself).

    :param observation_space: Observation space (a Box)
    :param action_space: Action space
    :param features_extractor: features extractor for the observation
    :param normalize_images: whether to normalize images (unused for Box observations)
    :param predicted_mask: 1.0 for each coordinate of s that is predicted, 0.0 for one that no step changes (the
        desired goal of a goal-conditioned task); None: every coordinate
    """

    features_extractor: BaseFeaturesExtractor
    half_width: th.Tensor
    predicted_mask: th.Tensor

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        features_extractor: BaseFeaturesExtractor,
        normalize_images: bool = True,
        predicted_mask: np.ndarray | None = None,
    ):
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.obs_dim = int(np.prod(observation_space.shape))
        _, half_width = _box_bounds(observation_space)
        self.register_buffer("half_width", th.as_tensor(half_width))
        mask = (
            np.ones(self.obs_dim, dtype=np.float32) if predicted_mask is None else np.asarray(predicted_mask, dtype=np.float32)
        )
        self.register_buffer("predicted_mask", th.as_tensor(mask))

    def _inputs(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """:return: the features of s and the action a, the input of every model of the change"""
        return th.cat([self.extract_features(obs, self.features_extractor), actions], dim=1)

    def delta_target(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        """:return: the label of eq. 7 in the units of the predicted change, shape (batch, obs_dim)"""
        return (th.flatten(next_obs, start_dim=1) - th.flatten(obs, start_dim=1)) / self.half_width


class PredictionNet(ObservationChangeModel):
    """
    Prediction network P(s, a) -> s' of eq. 7: the agent's model of the environment, with a learned model Ŵ(s, a)
    of whether the state it leads to is special.

    ``delta_net`` predicts the change of the observation, normalised by the observation space's half-widths,
    which is better conditioned than predicting s' itself; ``forward`` returns s' in observation units.
    ``special_net`` predicts, for the same transition, the logit of "s' is special": a target or a failure
    (W(s') != 0 in eq. 3) or a terminal state. It is learned from the w and the episode ends that the replay buffer
    holds, so that imagined rollouts (``RFPG(horizon > 1)``) know where an episode ends; the value there is
    G(s'), which eq. 5 regresses to W(s'). It models the *transition*, not the state, as Dreamer's continue
    predictor does: under a slip the outcome of (s, a) is uncertain, and the probability is then the chance that
    the step ends the episode.

    :param observation_space: Observation space (a Box)
    :param action_space: Action space
    :param net_arch: hidden layer sizes (of ``delta_net`` and of ``special_net``)
    :param features_extractor: features extractor for the observation
    :param features_dim: number of features
    :param activation_fn: activation function
    :param normalize_images: whether to normalize images (unused for Box observations)
    :param predicted_mask: 1.0 for each coordinate of s that P predicts, 0.0 for one that no step changes (the
        desired goal of a goal-conditioned task); None: P predicts every coordinate
    :param standardize_deltas: ``delta_net`` predicts each coordinate's change in units of its standard deviation,
        ``delta_scale`` (fitted by ``fit_delta_scale``), so that eq. 7 weighs every coordinate alike; without it, in
        the half-width units alone
    """

    low: th.Tensor
    high: th.Tensor
    delta_scale: th.Tensor | None

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        predicted_mask: np.ndarray | None = None,
        standardize_deltas: bool = False,
    ):
        super().__init__(observation_space, action_space, features_extractor, normalize_images, predicted_mask)
        self.obs_shape = observation_space.shape
        self.register_buffer("delta_scale", th.ones(self.obs_dim) if standardize_deltas else None)
        self.register_buffer("low", th.as_tensor(np.asarray(observation_space.low, dtype=np.float32).ravel()))
        self.register_buffer("high", th.as_tensor(np.asarray(observation_space.high, dtype=np.float32).ravel()))
        input_dim = features_dim + get_action_dim(action_space)
        self.delta_net = nn.Sequential(*create_mlp(input_dim, self.obs_dim, net_arch, activation_fn))
        self.special_net = nn.Sequential(*create_mlp(input_dim, 1, net_arch, activation_fn))

    def predict(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """
        The predicted (s' - s) / half_width and Ŵ(s, a), shapes (batch, obs_dim) and (batch, 1); the features of s are
        extracted once for both networks.
        """
        inputs = self._inputs(obs, actions)
        return self._delta(self.delta_net(inputs)), self.special_net(inputs)

    def predict_delta(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """:return: the predicted (s' - s) / half_width, shape (batch, obs_dim)"""
        return self._delta(self.delta_net(self._inputs(obs, actions)))

    def _delta(self, output: th.Tensor) -> th.Tensor:
        """``delta_net``'s output in the units of ``predict_delta``, the coordinates that no step changes zeroed"""
        if self.delta_scale is not None:
            output = output * self.delta_scale
        return output * self.predicted_mask

    @th.no_grad()
    def fit_delta_scale(self, obs: th.Tensor, next_obs: th.Tensor) -> None:
        """
        Sets ``delta_scale`` to the standard deviation of each coordinate's change over the transitions (s, s') given,
        1 where a coordinate does not change.
        """
        assert self.delta_scale is not None, "built without standardize_deltas"
        std = self.delta_target(obs, next_obs).std(dim=0)
        self.delta_scale.copy_(th.where(std > 1e-6, std, th.ones_like(std)))

    def loss(
        self,
        obs: th.Tensor,
        actions: th.Tensor,
        next_obs: th.Tensor,
        special_labels: th.Tensor | None = None,
        n_predicted: int | None = None,
    ) -> tuple[th.Tensor, th.Tensor | None, th.Tensor]:
        """
        The losses of the world model on a batch of transitions.

        eq. 7, (s' - P(s, a))^2, over the first ``n_predicted`` transitions, in normalised delta units; and, where
        ``special_labels`` are given, Ŵ's binary cross-entropy on every transition. Special transitions are rare, so
        the cross-entropy is balanced (``pos_weight``); a spurious end costs an imagined value target little.

        :param special_labels: 1.0 where s' is special, 0.0 elsewhere, shape (batch, 1); None: Ŵ is not trained
        :param n_predicted: number of leading transitions that eq. 7 is computed on (None: all)
        :return: eq. 7's loss, Ŵ's loss (None without labels) and P's residuals s' - P(s, a) on those transitions
            (detached, in normalised delta units), samples of the env's noise around the mean next state
        """
        n_predicted = len(obs) if n_predicted is None else n_predicted
        special_loss = None
        if special_labels is None:
            predicted_delta = self.predict_delta(obs[:n_predicted], actions[:n_predicted])
        else:
            predicted_delta, special_logits = self.predict(obs, actions)
            predicted_delta = predicted_delta[:n_predicted]
            n_special = special_labels.sum()
            pos_weight = (len(special_labels) - n_special) / n_special.clamp(min=1.0)
            special_loss = F.binary_cross_entropy_with_logits(special_logits, special_labels, pos_weight=pos_weight)
        delta_target = self.delta_target(obs[:n_predicted], next_obs[:n_predicted])
        residuals = (delta_target - predicted_delta).detach()
        # eq. 7 in the units delta_net predicts: standardised where delta_scale is set
        scale = 1.0 if self.delta_scale is None else self.delta_scale
        return F.mse_loss(predicted_delta / scale, delta_target / scale), special_loss, residuals

    def predict_special_logit(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Ŵ(s, a): the logit of the probability that s' is special, shape (batch, 1)"""
        return self.special_net(self._inputs(obs, actions))

    def next_observation(self, obs: th.Tensor, predicted_delta: th.Tensor, noise: th.Tensor | None = None) -> th.Tensor:
        """
        :param noise: added to the predicted change, in the units of ``predict_delta`` (None: none)
        :return: s + the predicted change, clipped to the observation space, in the shape of ``obs``
        """
        if noise is not None:
            predicted_delta = predicted_delta + noise
        next_obs = th.flatten(obs, start_dim=1) + predicted_delta * self.half_width
        next_obs = th.clamp(next_obs, self.low, self.high)
        return next_obs.reshape((-1, *self.obs_shape))

    def forward(self, obs: th.Tensor, actions: th.Tensor, noise: th.Tensor | None = None) -> th.Tensor:
        """:return: the predicted next observation p = P(s, a) (plus ``noise``, as in ``next_observation``)"""
        return self.next_observation(obs, self.predict_delta(obs, actions), noise)

    def predict_candidates(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """
        P(s, a_j) for several candidate actions a_j of each state: the features of s and their part of the first
        layer are computed once per state, not once per candidate, as ``forward`` on repeated states would.

        :param obs: shape (batch, *obs_shape)
        :param actions: shape (batch, n_candidates, action_dim)
        :return: the predicted next observations, shape (batch * n_candidates, *obs_shape), candidates of a state
            consecutive
        """
        batch_size, n_candidates = actions.shape[:2]
        features = self.extract_features(obs, self.features_extractor)
        first = self.delta_net[0]
        assert isinstance(first, nn.Linear)
        n_features = features.shape[1]
        # W [f; a] + b = (W_f f + b) + W_a a
        hidden = F.linear(features, first.weight[:, :n_features], first.bias).unsqueeze(1)
        hidden = (hidden + F.linear(actions, first.weight[:, n_features:])).reshape(batch_size * n_candidates, -1)
        predicted_delta = self._delta(self.delta_net[1:](hidden))
        return self.next_observation(obs.repeat_interleave(n_candidates, dim=0), predicted_delta)

    def imagine(self, obs: th.Tensor, actions: th.Tensor, noise: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """
        One imagined step: p = P(s, a) (plus ``noise``, as in ``next_observation``) and the probability that the step
        ends the episode, shapes (batch, *obs_shape) and (batch, 1).
        """
        predicted_delta, special_logit = self.predict(obs, actions)
        return self.next_observation(obs, predicted_delta, noise), th.sigmoid(special_logit)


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

    def _net_kwargs(self, key: str) -> dict[str, Any]:
        features_extractor = self.features_extractor_class(self.network_observation_space, **self.features_extractor_kwargs)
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
        actor = self.actor_target if deterministic and self.predict_with_target else self.actor
        return actor(observation)

    def describe_observations(self) -> str:
        """One line that says how the networks see the observation: the rule that each coordinate got."""
        n_unbounded = int(self.unbounded.sum())
        n_bounded = len(self.unbounded) - n_unbounded
        n_frequencies = self.features_extractor_kwargs.get("n_frequencies", 4)
        fourier = self.features_extractor_class is FourierFeaturesExtractor and n_frequencies > 0
        if self.observation_bounds is not None:
            parts = [f"{n_bounded} coordinates standardised by VecNormalize, clipped to {self.observation_bounds}"]
        else:
            parts = [f"{n_bounded} coordinates with finite bounds mapped to [-1, 1]"] if n_bounded else []
        if fourier and n_bounded:
            parts[-1] += f" with Fourier features ({n_frequencies} octaves)"
        if n_unbounded:
            parts.append(f"{n_unbounded} with an infinite bound standardised by the running statistics of the observations")
        return "observations: " + "; ".join(parts)

    @th.no_grad()
    def standardize_unbounded(self, mean: np.ndarray, std: np.ndarray) -> None:
        """
        Map each coordinate with an infinite bound to (s - mean) / std in every network's input, and measure its change
        in P's eq. 7 in units of std: the statistics of the observations seen so far (RFPG keeps them, as
        ``VecNormalize`` does), where a bounded coordinate uses its bounds. No-op without such coordinates.

        :param mean: the mean of each coordinate of the flat observation, shape (obs_dim,)
        :param std: their standard deviation, shape (obs_dim,); only the unbounded coordinates' entries are used
        """
        mask = self.unbounded.to(self.device)
        if not mask.any():
            return
        centre = th.as_tensor(mean, dtype=th.float32, device=self.device)[mask]
        scale = th.as_tensor(std, dtype=th.float32, device=self.device)[mask]
        for module in self.modules():
            if isinstance(module, BoxNormalizeExtractor):
                module.centre[mask] = centre
                module.half_width[mask] = scale
            elif isinstance(module, ObservationChangeModel):
                module.half_width[mask] = scale

    def set_training_mode(self, mode: bool) -> None:
        # SB3 sets the mode at every env step and every update; walking the modules of a network that is already in
        # the mode would cost as much as a small network's forward pass
        for network in self.trained_networks:
            if network.training != mode:
                network.set_training_mode(mode)
        self.training = mode


MlpPolicy = RFPGPolicy
MultiInputPolicy = RFPGPolicy
