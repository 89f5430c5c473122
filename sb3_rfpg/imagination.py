"""
Imagined rollouts through the prediction network P: eq. 5 unrolled over ``horizon`` steps of A-target, the value of
an action under eq. 4 over ``actor_horizon`` steps of A, and the best of random actions under that value.
"""

from collections.abc import Callable
from typing import NamedTuple

import torch as th
from stable_baselines3.common.preprocessing import get_action_dim

from sb3_rfpg.policies import RFPGPolicy, ValueNet
from sb3_rfpg.targets import imagined_value


def draw_residuals(residuals: th.Tensor | None, n: int) -> th.Tensor | None:
    """``n`` rows of ``residuals`` drawn with replacement (None: no noise)."""
    if residuals is None:
        return None
    return residuals[th.randint(len(residuals), (n,), device=residuals.device)]


class ImaginedRollout(NamedTuple):
    """An imagined rollout s_1 ... s_H of ``Imagination.rollout``."""

    #: the imagined states, shape (H, batch, *obs_shape)
    states: th.Tensor
    #: Ŵ's probability q_k that step k+1 ends the episode for k < H - 1, shape (H - 1, batch, 1)
    end_probabilities: th.Tensor
    #: the states' features (``RFPGPolicy.features``), shape (H, batch, features_dim); None where the networks extract
    #: their own
    features: th.Tensor | None


class Imagination:
    """
    The rollouts that RFPG imagines through its policy's P, A and A-target, and what they are worth under G.

    RFPG builds one from its settings with each policy. Every method that takes ``residuals`` adds a row drawn from
    them (P's errors on a batch, in its normalised delta units) to each imagined state.

    :param policy: the policy whose networks imagine and value the rollouts
    :param gamma: the discount of eq. 5
    :param horizon: the imagined steps of a value target (``RFPG``'s ``horizon``)
    :param actor_horizon: the imagined steps of eq. 4 (``RFPG``'s ``actor_horizon``)
    :param n_action_samples: how many uniformly random actions ``best_sampled_actions`` compares
    :param target_policy_noise: standard deviation of the Gaussian noise on A-target's action
    :param target_noise_clip: limit of the absolute value of that noise
    :param state_quantities: w of imagined states, in their shape with one column, for a goal-conditioned task whose
        imagined episodes end where the predicted achieved goal makes w != 0 (None: every imagined state is valued by G)
    :param value_bonus: a value added to G(p) at the predicted next states p that A maximises, shape (batch, 1)
    """

    def __init__(
        self,
        policy: RFPGPolicy,
        gamma: float,
        horizon: int,
        actor_horizon: int,
        n_action_samples: int,
        target_policy_noise: float,
        target_noise_clip: float,
        state_quantities: Callable[[th.Tensor], th.Tensor] | None = None,
        value_bonus: Callable[[th.Tensor], th.Tensor] | None = None,
    ):
        self.policy = policy
        self.gamma = gamma
        self.horizon = horizon
        self.actor_horizon = actor_horizon
        self.n_action_samples = n_action_samples
        self.target_policy_noise = target_policy_noise
        self.target_noise_clip = target_noise_clip
        self.state_quantities = state_quantities
        self.value_bonus = value_bonus

    def target_actions(self, observations: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        """
        A-target's action with clipped Gaussian noise (target policy smoothing), shape (batch, action_dim).

        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: A-target extracts them
        """
        actions = self.policy.actor_target(observations, features)
        if self.target_policy_noise > 0:
            noise = th.randn_like(actions) * self.target_policy_noise
            actions = (actions + noise.clamp(-self.target_noise_clip, self.target_noise_clip)).clamp(-1, 1)
        return actions

    def rollout(
        self, observations: th.Tensor, residuals: th.Tensor | None = None, features: th.Tensor | None = None
    ) -> ImaginedRollout:
        """
        An imagined rollout of ``horizon`` steps from s_0 = s through P and A-target: s_{k+1} = P(s_k, A-target(s_k) +
        clipped noise). Where the networks share their features extractor, each state's features are extracted once,
        for A-target and P at the next step and for G-target.

        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: extracted here
        """
        policy, predictor = self.policy, self.policy.predictor
        obs, n = observations, len(observations)
        if features is None:
            features = policy.features(obs)
        imagined, imagined_features, end_probabilities = [], [], []
        for step in range(self.horizon):
            actions, noise = self.target_actions(obs, features), draw_residuals(residuals, n)
            if step < self.horizon - 1:
                obs, end_probability = predictor.imagine(obs, actions, noise, features)
                end_probabilities.append(end_probability)
            else:
                obs = predictor(obs, actions, noise, features)
            features = policy.features(obs)
            imagined.append(obs)
            if features is not None:
                imagined_features.append(features)
        no_steps = th.zeros((0, n, 1), device=observations.device)
        return ImaginedRollout(
            th.stack(imagined),
            th.stack(end_probabilities) if end_probabilities else no_steps,
            th.stack(imagined_features) if imagined_features else None,
        )

    def value_targets(
        self, observations: th.Tensor, residuals: th.Tensor | None = None, features: th.Tensor | None = None
    ) -> th.Tensor:
        """
        eq. 5 unrolled ``horizon`` steps through P and A-target (``rollout``, ``value``), shape (batch, 1).

        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: extracted here
        """
        rollout = self.rollout(observations, residuals, features)
        # G-target of every imagined state in one batched pass: (horizon, batch, 1)
        states_features = None if rollout.features is None else rollout.features.flatten(end_dim=1)
        values = self.policy.value_net_target(rollout.states.flatten(end_dim=1), states_features)
        values = values.min(dim=1, keepdim=True).values.reshape(self.horizon, -1, 1)
        return self.value(rollout.states, values, rollout.end_probabilities)

    def value(self, states: th.Tensor, values: th.Tensor, end_probabilities: th.Tensor) -> th.Tensor:
        """
        ``imagined_value`` of an imagined rollout, shape (batch, 1). With ``state_quantities`` the imagined episode
        ends where w != 0, and is worth that w there.

        :param states: the imagined states s_1 ... s_H, shape (H, batch, *obs_shape)
        :param values: their values, shape (H, batch, 1)
        :param end_probabilities: Ŵ's q_k for k < H - 1, shape (H - 1, batch, 1)
        """
        if self.state_quantities is not None:
            w = self.state_quantities(states.detach())
            reached = w != 0
            values = th.where(reached, w, values)
            end_probabilities = th.maximum(end_probabilities, reached[:-1].float())
        return imagined_value(values, end_probabilities, self.gamma)

    def action_values(self, predicted_next: th.Tensor, value_net: ValueNet) -> th.Tensor:
        """What A maximises at the predicted next states p = P(s, a): G(p) (eq. 4), plus any bonus, shape (batch, 1)."""
        values = value_net(predicted_next).min(dim=1, keepdim=True).values
        if self.value_bonus is not None:
            values = values + self.value_bonus(predicted_next)
        return values

    def policy_value(
        self,
        observations: th.Tensor,
        actions: th.Tensor,
        value_net: ValueNet,
        residuals: th.Tensor | None = None,
        features: th.Tensor | None = None,
    ) -> th.Tensor:
        """
        eq. 4 over ``actor_horizon`` steps: the imagined value (``value``) of the rollout that takes ``actions`` in s and
        then follows A, s_1 = P(s, a), s_{k+1} = P(s_k, A(s_k)), with the values of ``action_values``, shape (batch, 1).
        With one step it is ``action_values`` at P(s, a). The gradient reaches A through every imagined state; Ŵ's end
        probabilities are held fixed, so that A cannot gain by moving the imagined ends.

        :param observations: s, shape (batch, *obs_shape)
        :param actions: a, shape (batch, action_dim)
        :param value_net: G, or G-target
        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: extracted here
        """
        predictor, n = self.policy.predictor, len(observations)
        if self.actor_horizon == 1:
            return self.action_values(predictor(observations, actions, draw_residuals(residuals, n), features), value_net)
        obs, action = observations, actions
        states, end_probabilities = [], []
        for step in range(self.actor_horizon):
            if step > 0:
                # The imagined states carry A's gradient: A and P extract their features themselves
                features = None
                action = self.policy.actor(obs)
            obs, end_probability = predictor.imagine(obs, action, draw_residuals(residuals, n), features)
            states.append(obs)
            # Ŵ is trained only with horizon > 1; without it no imagined step ends the episode
            end_probabilities.append(end_probability.detach() if self.horizon > 1 else th.zeros_like(end_probability))
        stacked = th.stack(states)
        values = self.action_values(stacked.flatten(end_dim=1), value_net).reshape(self.actor_horizon, n, 1)
        # q_k: the probability that s_{k+1} ends the episode, for k < H - 1 (the last state takes the rest)
        return self.value(stacked, values, th.stack(end_probabilities[:-1]))

    def best_sampled_actions(
        self, observations: th.Tensor, value_net: ValueNet, features: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """
        The best of ``n_action_samples`` uniformly random actions under ``policy_value`` and its value, shapes
        (batch, action_dim) and (batch, 1). Must be called under ``th.no_grad()``.

        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: extracted here
        """
        batch_size, n_samples = observations.shape[0], self.n_action_samples
        action_dim = get_action_dim(self.policy.action_space)
        candidates = th.rand((batch_size, n_samples, action_dim), device=observations.device) * 2 - 1
        if self.actor_horizon == 1:
            predicted = self.policy.predictor.predict_candidates(observations, candidates, features)
            values = self.action_values(predicted, value_net)
        else:
            repeated = observations.repeat_interleave(n_samples, dim=0)
            values = self.policy_value(repeated, candidates.flatten(end_dim=1), value_net)
        values = values.reshape(batch_size, n_samples)
        best_values, best_idx = values.max(dim=1, keepdim=True)
        return candidates[th.arange(batch_size), best_idx.squeeze(1)], best_values
