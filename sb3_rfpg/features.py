"""
What RFPG's networks see of an observation: the checks of the observation space, the flat layout of a ``GoalEnv``
observation, and the features extractors, which map each coordinate by the rule its bounds call for.
"""

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

GOAL_KEYS = ("observation", "achieved_goal", "desired_goal")
# The widest half-width of a coordinate's bounds that the networks map by; beyond it the coordinate counts as unbounded
WIDEST_BOUND = 1e6


def is_goal_space(observation_space: spaces.Space) -> bool:
    """Whether ``observation_space`` is a ``Dict`` of Boxes with Gymnasium-Robotics' three ``GoalEnv`` keys."""
    return (
        isinstance(observation_space, spaces.Dict)
        and set(observation_space.spaces) == set(GOAL_KEYS)
        and all(isinstance(space, spaces.Box) for space in observation_space.spaces.values())
    )


class GoalLayout:
    """
    Where each part of a ``GoalEnv`` observation lies in the flat vector that RFPG's networks see:
    ``[observation, achieved_goal, desired_goal]``, each part flattened.

    :param observation_space: a ``Dict`` space with the keys ``observation``, ``achieved_goal`` and ``desired_goal``
    """

    def __init__(self, observation_space: spaces.Dict):
        if not is_goal_space(observation_space):
            raise ValueError(
                f"A goal-conditioned observation space is a Dict of Boxes with the keys {GOAL_KEYS}, got {observation_space}"
            )
        self.observation_space = observation_space
        self.boxes = {key: cast(spaces.Box, observation_space[key]) for key in GOAL_KEYS}
        sizes = [int(np.prod(self.boxes[key].shape)) for key in GOAL_KEYS]
        ends = np.cumsum(sizes)
        self.slices = {key: slice(int(end - size), int(end)) for key, size, end in zip(GOAL_KEYS, sizes, ends, strict=True)}
        low = np.concatenate([np.asarray(self.boxes[key].low, dtype=np.float32).ravel() for key in GOAL_KEYS])
        high = np.concatenate([np.asarray(self.boxes[key].high, dtype=np.float32).ravel() for key in GOAL_KEYS])
        self.flat_space = spaces.Box(low, high, dtype=np.float32)
        self.achieved = self.slices["achieved_goal"]
        self.desired = self.slices["desired_goal"]

    def flatten(self, observation: dict[str, Any]) -> Any:
        """The flat vectors of a dict of arrays or tensors with a leading batch dimension, shape (batch, flat_dim)."""
        parts = [observation[key].reshape(len(observation[key]), -1) for key in GOAL_KEYS]
        if isinstance(parts[0], th.Tensor):
            return th.cat([part.float() for part in parts], dim=1)
        return np.concatenate(parts, axis=1).astype(np.float32)

    def unflatten(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """The dict of arrays of flat vectors of shape (batch, flat_dim)."""
        return {key: flat[:, self.slices[key]].reshape(-1, *self.boxes[key].shape) for key in GOAL_KEYS}

    def pool_goals(self, mean: np.ndarray, var: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        The statistics of the flat observation with the achieved and the desired goal's pooled (the mean and variance
        of the two parts taken together, each given half the weight), so that a standardised achieved goal equals the
        standardised desired goal where the two are equal: the goal's distance reads in one unit.

        :param mean: each coordinate's mean, shape (flat_dim,)
        :param var: each coordinate's variance, shape (flat_dim,)
        :return: new arrays, the pooled mean and variance
        """
        mean, var = np.array(mean, dtype=np.float64), np.array(var, dtype=np.float64)
        achieved, desired = (mean[self.achieved], var[self.achieved]), (mean[self.desired], var[self.desired])
        pooled_mean = (achieved[0] + desired[0]) / 2
        pooled_var = (achieved[1] + desired[1]) / 2 + ((achieved[0] - desired[0]) / 2) ** 2
        for part in (self.achieved, self.desired):
            mean[part], var[part] = pooled_mean, pooled_var
        return mean, var

    def predicted_mask(self) -> np.ndarray:
        """1.0 on the coordinates that the prediction network predicts; 0.0 on the desired goal, which no step changes."""
        mask = np.ones(self.flat_space.shape, dtype=np.float32)
        mask[self.desired] = 0.0
        return mask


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
    """
    Whether each coordinate of the flat observation has finite bounds, ``low < high``, at most ``WIDEST_BOUND`` from
    their centre, shape (obs_dim,). Wider bounds are an env's stand-in for none (float32's largest value, 1e10):
    mapped by them, the observations would all be near 0.
    """
    low = np.asarray(observation_space.low, dtype=np.float64).ravel()
    high = np.asarray(observation_space.high, dtype=np.float64).ravel()
    # An infinite bound gives an infinite (or, for two, an undefined) half-width, which fails the comparison
    with np.errstate(invalid="ignore"):
        return (high > low) & ((high - low) / 2.0 <= WIDEST_BOUND)


def box_bounds(observation_space: spaces.Box) -> tuple[np.ndarray, np.ndarray]:
    """
    Centre and half-width of each observation coordinate; (0, 1) where it is unbounded (``bounded_coordinates``), until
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
    Flattens a Box observation and maps it to [-1, 1] with the space's bounds, where they are finite; a coordinate
    with an infinite bound is standardised once ``RFPGPolicy.standardize_unbounded`` has set its mean and standard
    deviation (it passes through unchanged before), and clipped at ``CLIP_STANDARDIZED``.

    :param observation_space: a Box observation space
    """

    centre: th.Tensor
    half_width: th.Tensor

    def __init__(self, observation_space: spaces.Box) -> None:
        check_box_observation_space(observation_space)
        super().__init__(observation_space, int(np.prod(observation_space.shape)))
        centre, half_width = box_bounds(observation_space)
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
    than MLPs of x alone, such as a hole's rim beside a one-cell gap. Only the coordinates with finite bounds
    (``bounded_coordinates``) get sines: a standardised one is not in [-1, 1], and its octaves would draw no edge.

    :param observation_space: a Box observation space
    :param n_frequencies: number of octaves k; the features are the observation and 2 * n_frequencies per bounded
        coordinate. 0 gives the normalised observation alone, as ``BoxNormalizeExtractor``
    """

    frequencies: th.Tensor
    bounded: th.Tensor | None

    def __init__(self, observation_space: spaces.Box, n_frequencies: int = 4) -> None:
        if n_frequencies < 0:
            raise ValueError(f"n_frequencies must be a number of octaves >= 0, got {n_frequencies}")
        bounded = bounded_coordinates(observation_space)
        super().__init__(observation_space, bounded.size + 2 * n_frequencies * int(bounded.sum()))
        self.normalize = BoxNormalizeExtractor(observation_space)
        # Where every coordinate is bounded, all of them (no copy); else the bounded ones
        self.register_buffer("bounded", None if bounded.all() else th.as_tensor(bounded.nonzero()[0]))
        octaves = np.pi * 2.0 ** th.arange(n_frequencies, dtype=th.float32)
        self.register_buffer("frequencies", octaves.expand(int(bounded.sum()), -1).clone())  # (n_bounded, n_frequencies)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        x = self.normalize(observations)
        bounded = x if self.bounded is None else x[:, self.bounded]
        angles = (bounded.unsqueeze(-1) * self.frequencies).flatten(start_dim=1)
        return th.cat([x, th.sin(angles), th.cos(angles)], dim=1)
