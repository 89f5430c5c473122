"""
The value targets of eq. 5 as pure functions of tensors: which next states are special, a training batch, the value of
an imagined rollout and the outcome bound.
"""

from collections.abc import Callable
from typing import NamedTuple

import torch as th

from sb3_rfpg.buffers import StateQuantitySamples


def outcome_bounded(targets: th.Tensor, steps_to_outcome: th.Tensor, outcomes: th.Tensor, gamma: float) -> th.Tensor:
    """
    Value targets raised to what the stored segment got from each state, gamma^k * w(s_k) at the special state s_k
    that ended it k steps on: the value of s is at least that (the behaviour policy reached s_k from s), which carries a
    target's value back along every stored path to it at once, not H steps per update. A state whose segment has no
    known outcome (``steps_to_outcome`` -1) keeps its target.

    :param targets: shape (batch, 1)
    :param steps_to_outcome: k, shape (batch, 1), -1 where not known
    :param outcomes: w(s_k), shape (batch, 1)
    """
    achieved = th.pow(gamma, steps_to_outcome.float()) * outcomes
    return th.where(steps_to_outcome > 0, th.maximum(targets, achieved), targets)


def special_states(samples: StateQuantitySamples) -> th.Tensor:
    """Next states whose value is their own w (eq. 5 and 6): terminal states and targets or failures, shape (n, 1)."""
    return (samples.dones > 0) | (samples.state_quantities != 0)


class TrainingBatch(NamedTuple):
    """
    The transitions of one gradient step: the ``n_sampled`` samples of Algorithm 1 line 8, followed by the extra
    transitions into a target state (``target_batch_size``).
    """

    samples: StateQuantitySamples
    n_sampled: int
    #: the features of ``samples.observations`` that every network sees (``RFPGPolicy.features``), None where each
    #: network extracts its own
    features: th.Tensor | None = None

    @property
    def sampled(self) -> StateQuantitySamples:
        """The first ``n_sampled`` transitions: the states whose value targets (eq. 5) and actions (eq. 4) are learned."""
        return StateQuantitySamples(*(tensor[: self.n_sampled] for tensor in self.samples))

    @property
    def sampled_features(self) -> th.Tensor | None:
        """The features of the ``sampled`` states, None without ``features``."""
        return None if self.features is None else self.features[: self.n_sampled]

    @property
    def special(self) -> th.Tensor:
        """The special next states of the batch (``special_states``), shape (n, 1)."""
        return special_states(self.samples)

    def regressed_states(
        self, special_rows: th.Tensor, features: Callable[[th.Tensor], th.Tensor | None]
    ) -> tuple[th.Tensor, th.Tensor | None]:
        """
        The states that eq. 6 regresses G on, the sampled states followed by the batch's special next states, and their
        features (None without ``features``).

        :param special_rows: which of the batch's next states are special, shape (batch,)
        :param features: the features of states (``RFPGPolicy.features``)
        """
        special_next = self.samples.next_observations[special_rows]
        states = th.cat([self.samples.observations[: self.n_sampled], special_next])
        special_features = features(special_next)
        if self.features is None or special_features is None:
            return states, None
        return states, th.cat([self.features[: self.n_sampled], special_features])


def imagined_value(values: th.Tensor, end_probabilities: th.Tensor, gamma: float) -> th.Tensor:
    """
    The value target of eq. 5 unrolled over an imagined rollout s_1 ... s_H of H steps, shape (batch, 1).

    Step k+1 ends the imagined episode with probability q_k; an episode that ends at s_{k+1} is worth the value
    there, G'(s_{k+1}) (which eq. 6 regresses to W(s_{k+1}) at a special state), and one that lasts H steps is worth
    G'(s_H)::

        V(s) = sum_{k < H-1} gamma^(k+1) * prod_{j<k} (1 - q_j) * q_k * G'(s_{k+1})
               + gamma^H * prod_{j<H-1} (1 - q_j) * G'(s_H)

    A spurious end (q_k > 0 at a general state) only shortens the horizon there: G'(s_{k+1}) is still a valid bootstrap.
    With H = 1 this is gamma * G'(s_1), the one-step target of eq. 5.

    :param values: G'(s_{k+1}) for k < H, shape (H, batch, 1)
    :param end_probabilities: q_k for k < H - 1, shape (H - 1, batch, 1)
    :param gamma: the discount of eq. 5
    """
    horizon = len(values)
    # Probability that the imagined episode ends at step k+1: (1 - q_0) ... (1 - q_{k-1}) q_k, the last step gets the rest
    continuing = th.cumprod(1.0 - end_probabilities, dim=0)
    ones = th.ones_like(values[:1])
    ends = th.cat([end_probabilities, ones]) * th.cat([ones, continuing])
    discounts = gamma ** th.arange(1, horizon + 1, device=values.device, dtype=values.dtype)
    return (discounts.reshape(-1, 1, 1) * ends * values).sum(dim=0)
