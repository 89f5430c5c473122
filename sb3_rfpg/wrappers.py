import inspect
from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from sb3_rfpg.buffers import STATE_QUANTITY_KEY

Predicate = Callable[..., Any]


def _takes_info(predicate: Predicate) -> bool:
    try:
        return "info" in inspect.signature(predicate).parameters
    except (TypeError, ValueError):  # builtins without a signature
        return False


class StateQuantityWrapper(gym.Wrapper):
    """
    Makes any Gymnasium env reward-free for RFPG: it reports the state quantity w of eq. 3,
    +1 in a target state, -1 in a failure state and 0 otherwise, as ``info["state_quantity"]``,
    and ``info["is_success"]`` (w == 1), on every step.

    The reward passes through untouched, so that baselines and evaluation still see it; RFPG never reads it.

    .. code-block:: python

        env = StateQuantityWrapper(
            gym.make("MountainCarContinuous-v0"),
            is_target=lambda obs: obs[..., 0] >= 0.45,
        )

    :param env: the environment to wrap
    :param is_target: predicate on the observation: is it a target state (the set I of §3.1)? It may take
        an ``info`` keyword argument to read the info dict too. Vectorised predicates (on a batch of
        observations, returning a boolean array) also work with ``state_quantity()``.
    :param is_failure: predicate on the observation: is it a failure state (the set E)? ``None``: no failure states.
    :param terminate: end the episode (``terminated=True``) when a target or failure state is reached
    """

    def __init__(
        self,
        env: gym.Env,
        is_target: Predicate | None = None,
        is_failure: Predicate | None = None,
        terminate: bool = True,
    ):
        super().__init__(env)
        if is_target is None and is_failure is None:
            raise ValueError("StateQuantityWrapper needs is_target, is_failure or both: otherwise w is always 0")
        for name, predicate in (("is_target", is_target), ("is_failure", is_failure)):
            if predicate is not None and not callable(predicate):
                raise TypeError(f"{name} must be a callable predicate on the observation, got {predicate!r}")
        self.is_target = is_target
        self.is_failure = is_failure
        self.terminate = terminate

    @staticmethod
    def _evaluate(name: str, predicate: Predicate | None, observations: Any, info: dict[str, Any] | None) -> np.ndarray:
        if predicate is None:
            return np.zeros(np.shape(observations)[:-1] if np.ndim(observations) > 1 else (), dtype=bool)
        result = predicate(observations, info=info) if _takes_info(predicate) else predicate(observations)
        if not (isinstance(result, bool | np.bool_) or (isinstance(result, np.ndarray) and result.dtype == np.bool_)):
            raise TypeError(
                f"{name} must return a bool (or a boolean array for a batch), got {result!r} of type {type(result).__name__}; "
                "compare explicitly, e.g. `lambda obs: bool(obs[0] >= 0.45)`"
            )
        return np.asarray(result)

    def state_quantity(self, observations: Any, info: dict[str, Any] | None = None) -> np.ndarray:
        """
        W(s) of eq. 3 for one observation or a batch of them (with vectorised predicates).

        :raises ValueError: if a state is both a target and a failure
        """
        target = self._evaluate("is_target", self.is_target, observations, info)
        failure = self._evaluate("is_failure", self.is_failure, observations, info)
        if np.any(target & failure):
            raise ValueError(
                "is_target and is_failure are both true for the same state: a state is a target or a failure, not both"
            )
        return target.astype(np.int8) - failure.astype(np.int8)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        w = int(self.state_quantity(obs, info))
        return obs, {**info, STATE_QUANTITY_KEY: w, "is_success": w == 1}

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        w = int(self.state_quantity(obs, info))
        info = {**info, STATE_QUANTITY_KEY: w, "is_success": w == 1}
        if self.terminate and w != 0:
            terminated = True
        return obs, reward, terminated, truncated, info
