"""
RFPG's model of the environment: the prediction network P(s, a) -> s' of eq. 7 and its end-of-episode model Ŵ, on the
change of the observation that every model of a step shares (``ObservationChangeModel``).
"""

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from torch import nn
from torch.nn import functional as F

from sb3_rfpg.features import box_bounds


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
        _, half_width = box_bounds(observation_space)
        self.register_buffer("half_width", th.as_tensor(half_width))
        mask = (
            np.ones(self.obs_dim, dtype=np.float32) if predicted_mask is None else np.asarray(predicted_mask, dtype=np.float32)
        )
        self.register_buffer("predicted_mask", th.as_tensor(mask))

    def _inputs(self, obs: th.Tensor, actions: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        """
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: the features of s and the action a, the input of every model of the change
        """
        if features is None:
            features = self.extract_features(obs, self.features_extractor)
        return th.cat([features, actions], dim=1)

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

    def predict(self, obs: th.Tensor, actions: th.Tensor, features: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """
        The predicted (s' - s) / half_width and Ŵ(s, a), shapes (batch, obs_dim) and (batch, 1); the features of s are
        extracted once for both networks.

        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        """
        inputs = self._inputs(obs, actions, features)
        return self._delta(self.delta_net(inputs)), self.special_net(inputs)

    def predict_delta(self, obs: th.Tensor, actions: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        """
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: the predicted (s' - s) / half_width, shape (batch, obs_dim)
        """
        return self._delta(self.delta_net(self._inputs(obs, actions, features)))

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
        features: th.Tensor | None = None,
    ) -> tuple[th.Tensor, th.Tensor | None, th.Tensor]:
        """
        The losses of the world model on a batch of transitions.

        eq. 7, (s' - P(s, a))^2, over the first ``n_predicted`` transitions, in normalised delta units; and, where
        ``special_labels`` are given, Ŵ's binary cross-entropy on every transition. Special transitions are rare, so
        the cross-entropy is balanced (``pos_weight``); a spurious end costs an imagined value target little.

        :param special_labels: 1.0 where s' is special, 0.0 elsewhere, shape (batch, 1); None: Ŵ is not trained
        :param n_predicted: number of leading transitions that eq. 7 is computed on (None: all)
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: eq. 7's loss, Ŵ's loss (None without labels) and P's residuals s' - P(s, a) on those transitions
            (detached, in normalised delta units), samples of the env's noise around the mean next state
        """
        n_predicted = len(obs) if n_predicted is None else n_predicted
        special_loss = None
        if special_labels is None:
            predicted_features = None if features is None else features[:n_predicted]
            predicted_delta = self.predict_delta(obs[:n_predicted], actions[:n_predicted], predicted_features)
        else:
            predicted_delta, special_logits = self.predict(obs, actions, features)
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

    def forward(
        self, obs: th.Tensor, actions: th.Tensor, noise: th.Tensor | None = None, features: th.Tensor | None = None
    ) -> th.Tensor:
        """
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: the predicted next observation p = P(s, a) (plus ``noise``, as in ``next_observation``)
        """
        return self.next_observation(obs, self.predict_delta(obs, actions, features), noise)

    def predict_candidates(self, obs: th.Tensor, actions: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        """
        P(s, a_j) for several candidate actions a_j of each state: the features of s and their part of the first
        layer are computed once per state, not once per candidate, as ``forward`` on repeated states would.

        :param obs: shape (batch, *obs_shape)
        :param actions: shape (batch, n_candidates, action_dim)
        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        :return: the predicted next observations, shape (batch * n_candidates, *obs_shape), candidates of a state
            consecutive
        """
        batch_size, n_candidates = actions.shape[:2]
        if features is None:
            features = self.extract_features(obs, self.features_extractor)
        first = self.delta_net[0]
        assert isinstance(first, nn.Linear)
        n_features = features.shape[1]
        # W [f; a] + b = (W_f f + b) + W_a a
        hidden = F.linear(features, first.weight[:, :n_features], first.bias).unsqueeze(1)
        hidden = (hidden + F.linear(actions, first.weight[:, n_features:])).reshape(batch_size * n_candidates, -1)
        predicted_delta = self._delta(self.delta_net[1:](hidden))
        return self.next_observation(obs.repeat_interleave(n_candidates, dim=0), predicted_delta)

    def imagine(
        self, obs: th.Tensor, actions: th.Tensor, noise: th.Tensor | None = None, features: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """
        One imagined step: p = P(s, a) (plus ``noise``, as in ``next_observation``) and the probability that the step
        ends the episode, shapes (batch, *obs_shape) and (batch, 1).

        :param features: the features of ``obs`` extracted beforehand (``RFPGPolicy.features``), None: extracted here
        """
        predicted_delta, special_logit = self.predict(obs, actions, features)
        return self.next_observation(obs, predicted_delta, noise), th.sigmoid(special_logit)
