"""
Novelty exploration for RFPG, an opt-in extension: ``NoveltyRFPG`` explores towards novelty where held random actions
never reach a target (docs/algorithm.md, "Exploration").

A learns to maximise G(P(s, A(s))) + beta * U(P(s, A(s))) (eq. 4 with a novelty term), where U(s) is a value network
of the discounted novelty ahead of s: the error of a random network distillation at s' (``NoveltyNet``) or the
disagreement of an ensemble of prediction networks at (s, a) (``DisagreementNet``). beta decays as targets are stored.
"""

import itertools
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import polyak_update
from torch import nn
from torch.nn import functional as F

from sb3_rfpg.buffers import StateQuantitySamples
from sb3_rfpg.policies import EnsembleLinear, RFPGPolicy, ValueNet
from sb3_rfpg.rfpg import RFPG
from sb3_rfpg.world_model import ObservationChangeModel

# What the novelty of a transition is: the error of a random network distillation, or an ensemble's disagreement
NOVELTY_SOURCES = ("rnd", "disagreement")


class NoveltyNet(BaseModel):
    """
    Novelty of a state by random network distillation (RND, Burda et al. 2019): a randomly initialised network f(s)
    that stays fixed, and a predictor f̂(s) trained to match it on the states the agent has visited. The error
    ||f̂(s) - f(s)||^2 is large on states unlike those seen, whatever the dynamics: it needs no reward and no target.

    :param observation_space: Observation space
    :param action_space: Action space (unused, kept for ``BaseModel``)
    :param net_arch: hidden layer sizes of f and f̂
    :param features_extractor: features extractor of f and f̂
    :param features_dim: number of features
    :param activation_fn: activation function
    :param normalize_images: whether to normalize images (unused for Box observations)
    :param n_outputs: size of f's output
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
        n_outputs: int = 32,
    ):
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.random_net = nn.Sequential(*create_mlp(features_dim, n_outputs, net_arch, activation_fn))
        self.random_net.requires_grad_(False)
        self.distilled_net = nn.Sequential(*create_mlp(features_dim, n_outputs, net_arch, activation_fn))

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """:return: the distillation error ||f̂(s) - f(s)||^2 / n_outputs of each state, shape (batch, 1)"""
        features = self.extract_features(obs, self.features_extractor)
        return (self.distilled_net(features) - self.random_net(features)).pow(2).mean(dim=1, keepdim=True)


class DisagreementNet(ObservationChangeModel):
    """
    Novelty of a transition by the disagreement of an ensemble of prediction networks (Pathak et al. 2019; Plan2Explore,
    Sekar et al. 2020): ``n_members`` models of s' - s given (s, a), each as P's ``delta_net`` (the change of the
    observation over the space's half-widths), initialised apart and trained on the same transitions. Where the
    transitions have been seen they agree; where they have not, each extrapolates its own way. The variance of
    their predictions needs no reward and no target, and it stays low where the env itself is noisy but well known,
    where a model's error would not.

    :param observation_space: Observation space (a Box)
    :param action_space: Action space
    :param net_arch: hidden layer sizes of each member
    :param features_extractor: features extractor for the observation
    :param features_dim: number of features
    :param activation_fn: activation function
    :param normalize_images: whether to normalize images (unused for Box observations)
    :param n_members: number of prediction networks in the ensemble
    :param predicted_mask: as ``PredictionNet``'s: 0.0 for each coordinate that no step changes (None: none)
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_members: int = 5,
        predicted_mask: np.ndarray | None = None,
    ):
        if n_members < 2:
            raise ValueError(f"An ensemble needs at least 2 members to disagree, got n_members={n_members}")
        super().__init__(observation_space, action_space, features_extractor, normalize_images, predicted_mask)
        self.n_members = n_members
        layers: list[nn.Module] = []
        sizes = [features_dim + get_action_dim(action_space), *net_arch]
        for in_features, out_features in itertools.pairwise(sizes):
            layers += [EnsembleLinear(n_members, in_features, out_features), activation_fn()]
        layers.append(EnsembleLinear(n_members, sizes[-1], self.obs_dim))
        self.delta_nets = nn.Sequential(*layers)

    def predict_deltas(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """:return: each member's predicted (s' - s) / half_width, shape (n_members, batch, obs_dim)"""
        inputs = self._inputs(obs, actions)
        return self.delta_nets(inputs.unsqueeze(0).expand(self.n_members, -1, -1)) * self.predicted_mask

    def loss(self, obs: th.Tensor, actions: th.Tensor, next_obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """
        :return: the members' mean squared error on the observed change (eq. 7 for each of them, in P's units), and
            the disagreement on each transition (detached), shape (batch, 1)
        """
        deltas = self.predict_deltas(obs, actions)
        target = self.delta_target(obs, next_obs)
        disagreement = deltas.detach().var(dim=0).mean(dim=1, keepdim=True)
        return F.mse_loss(deltas, target.unsqueeze(0).expand_as(deltas)), disagreement

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """:return: the disagreement of the members on each (s, a), the variance of their predictions averaged over the
        coordinates, shape (batch, 1)"""
        return self.predict_deltas(obs, actions).var(dim=0).mean(dim=1, keepdim=True)


class NoveltyPolicy(RFPGPolicy):
    """
    ``RFPGPolicy`` with the networks of novelty exploration: the novelty network (``NoveltyNet`` for ``"rnd"``,
    ``DisagreementNet`` for ``"disagreement"``) and the novelty value U(s) with its target, value networks of their own.

    :param novelty: the novelty source, one of ``NOVELTY_SOURCES`` (``NoveltyRFPG`` sets it from its
        ``novelty_source``)
    :param kwargs: ``RFPGPolicy``'s parameters
    """

    novelty_net: NoveltyNet | DisagreementNet
    novelty_value: ValueNet
    novelty_value_target: ValueNet

    def __init__(self, *args: Any, novelty: str = "rnd", **kwargs: Any):
        if novelty not in NOVELTY_SOURCES:
            raise ValueError(f"novelty must be one of {NOVELTY_SOURCES}, got {novelty!r}")
        self.novelty = novelty
        super().__init__(*args, **kwargs)

    def _build_networks(self) -> None:
        super()._build_networks()
        if self.novelty == "rnd":
            self.novelty_net = NoveltyNet(**self._net_kwargs("vf")).to(self.device)
        else:
            self.novelty_net = DisagreementNet(**self._net_kwargs("pn"), predicted_mask=self._predicted_mask()).to(self.device)
        self.novelty_value = ValueNet(**self._net_kwargs("vf"), n_values=1).to(self.device)
        self.novelty_value_target = ValueNet(**self._net_kwargs("vf"), n_values=1).to(self.device)
        self.novelty_value_target.load_state_dict(self.novelty_value.state_dict())

    @property
    def trained_networks(self) -> list[BaseModel]:
        return [*super().trained_networks, self.novelty_net, self.novelty_value]

    @property
    def target_networks(self) -> list[BaseModel]:
        return [*super().target_networks, self.novelty_value_target]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "novelty": self.novelty}


class NoveltyRFPG(RFPG):
    """
    RFPG with novelty exploration: A maximises G(P(s, A(s))) + beta * U(P(s, A(s))) (eq. 4), and the
    policy-improvement term ranks its sampled actions by the same sum. U(s) is the discounted novelty ahead of s
    (``novelty_source``), so that A goes where the states are unlike those seen: exploration that keeps going where
    held random actions never reach a target, such as MountainCar with a weaker engine. A acts from
    ``learning_starts`` on, not randomly until the first outcome. On tasks whose random actions find targets, RFPG's
    own exploration is the better one: novelty loses a seed of the 8x8 lake and destabilises CartPole, which has no
    target to end it (docs/algorithm.md, "Exploration").

    :param policy: The policy model to use (MlpPolicy or MultiInputPolicy, both ``NoveltyPolicy``)
    :param env: The environment to learn from, as ``RFPG``'s
    :param novelty_coef: the largest weight beta of the novelty value U in A's objective
    :param novelty_half_life: number of stored target transitions after which beta is half of ``novelty_coef``:
        beta = novelty_coef / (1 + n_targets / novelty_half_life)
    :param novelty_source: what the novelty of a transition (s, a, s') is: ``"rnd"``, the error of a random network
        distillation at s' (``NoveltyNet``: states unlike those seen), or ``"disagreement"``, the variance of an
        ensemble of prediction networks at (s, a) (``DisagreementNet``: where the model of the env is unsure)
    :param kwargs: ``RFPG``'s parameters
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": NoveltyPolicy,
        "MultiInputPolicy": NoveltyPolicy,
    }
    policy: NoveltyPolicy
    # A explores towards novelty from the first update: no all-random phase until the first outcome
    explore_until_outcome = False

    def __init__(
        self,
        policy: str | type[NoveltyPolicy],
        env: GymEnv | str,
        novelty_coef: float = 1.0,
        novelty_half_life: float = 10.0,
        novelty_source: str = "rnd",
        **kwargs: Any,
    ):
        if novelty_coef <= 0:
            raise ValueError(
                f"novelty_coef must be a positive weight (RFPG itself explores without novelty), got {novelty_coef}"
            )
        if novelty_half_life <= 0:
            raise ValueError(f"novelty_half_life must be a positive number of target transitions, got {novelty_half_life}")
        if novelty_source not in NOVELTY_SOURCES:
            raise ValueError(f"novelty_source must be 'rnd' or 'disagreement', got {novelty_source!r}")
        self.novelty_coef = novelty_coef
        self.novelty_half_life = novelty_half_life
        self.novelty_source = novelty_source
        # Running mean of the batches' novelty, which u(s') is relative to (0: no batch yet)
        self._novelty_scale = 0.0
        self._novelty_losses: list[tuple[float, float]] = []
        kwargs["policy_kwargs"] = {**(kwargs.get("policy_kwargs") or {}), "novelty": novelty_source}
        super().__init__(policy, env, **kwargs)

    def _create_aliases(self) -> None:
        super()._create_aliases()
        self.novelty_net = self.policy.novelty_net
        self.novelty_value = self.policy.novelty_value
        self.novelty_value_target = self.policy.novelty_value_target
        self.imagination.value_bonus = self._novelty_bonus

    def _novelty_weight(self) -> float:
        """beta of the novelty value: ``novelty_coef / (1 + n_targets / novelty_half_life)``."""
        n_targets = len(self.replay_buffer.target_indices())  # type: ignore[union-attr]
        return self.novelty_coef / (1.0 + n_targets / self.novelty_half_life)

    def _novelty_bonus(self, predicted_next: th.Tensor) -> th.Tensor:
        """beta * U(p) at the predicted next states p = P(s, a), added to G(p) in what A maximises, shape (batch, 1)."""
        return self._novelty_weight() * self.novelty_value(predicted_next)

    def _train_extension(self, sampled: StateQuantitySamples) -> None:
        """
        The novelty network on the sampled transitions (its distillation at s', or each ensemble member's eq. 7 on
        (s, a, s')), U(s) on what it measures, and U-target's soft update with A's.
        """
        if isinstance(self.novelty_net, DisagreementNet):
            novelty_loss, novelty = self.novelty_net.loss(sampled.observations, sampled.actions, sampled.next_observations)
        else:
            errors = self.novelty_net(sampled.next_observations)
            novelty_loss, novelty = errors.mean(), errors.detach()
        with th.no_grad():
            targets = self._novelty_value_targets(novelty, sampled.next_observations)
        novelty_value_loss = F.mse_loss(self.novelty_value(sampled.observations), targets)
        self._novelty_losses.append((novelty_loss.item(), novelty_value_loss.item()))
        for network, loss in ((self.novelty_net, novelty_loss), (self.novelty_value, novelty_value_loss)):
            network.optimizer.zero_grad()
            loss.backward()
            network.optimizer.step()
        if self._n_updates % self.policy_delay == 0:
            polyak_update(self.novelty_value.parameters(), self.novelty_value_target.parameters(), self.tau)

    def _novelty_value_targets(self, errors: th.Tensor, next_observations: th.Tensor) -> th.Tensor:
        """
        U's targets (1 - gamma) * u + gamma * U-target(s'), where u is the novelty of the transition (s, a, s')
        relative to the running mean of the batches' novelty (1: as novel as the transitions learned from), shape
        (batch, 1). Novelty does not end with the episode (as in RND): a state where episodes end is no less worth
        visiting. Must be called under ``th.no_grad()``; updates the running mean.

        :param errors: the novelty of each transition (the distillation error at s', or the disagreement at (s, a)),
            shape (batch, 1)
        """
        batch_novelty = errors.mean().item()
        scale = self._novelty_scale
        self._novelty_scale = batch_novelty if scale == 0 else 0.99 * scale + 0.01 * batch_novelty
        novelty = errors / max(self._novelty_scale, 1e-12)
        return (1 - self.gamma) * novelty + self.gamma * self.novelty_value_target(next_observations)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self._novelty_losses = []
        super().train(gradient_steps, batch_size)
        novelty_losses, novelty_value_losses = zip(*self._novelty_losses, strict=True)
        self.logger.record("train/novelty_loss", np.mean(novelty_losses))
        self.logger.record("train/novelty_value_loss", np.mean(novelty_value_losses))
        self.logger.record("train/novelty_weight", self._novelty_weight())

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "novelty_net", "novelty_value", "novelty_value_target", "_novelty_losses"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "novelty_net.optimizer", "novelty_value.optimizer"], variables
