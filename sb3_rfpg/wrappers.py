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


class GoalStateQuantityWrapper(gym.Wrapper):
    """
    Makes a goal-conditioned env (Gymnasium-Robotics' ``GoalEnv`` convention: ``observation``, ``achieved_goal`` and
    ``desired_goal`` in a ``Dict``) reward-free for goal-conditioned RFPG. A state is a target where its achieved goal
    reaches the desired goal and a failure where ``is_failure`` says so, whatever the goal. The wrapper reports w as
    ``info["state_quantity"]`` on every step and adds ``compute_state_quantity(achieved_goal, desired_goal, info)``,
    vectorised as ``compute_reward`` is, with which the replay buffer recomputes w for relabelled goals (a failure
    that the buffer stored stays one under every goal).

    An env's ``compute_reward`` alone cannot give w: Fetch's reward is 0 at the goal and -1 elsewhere, PointMaze's
    1 and 0. This wrapper asks for the success criterion instead.

    .. code-block:: python

        env = GoalStateQuantityWrapper(gym.make("FetchReach-v4"))  # the env's own distance_threshold, 5 cm
        env = GoalStateQuantityWrapper(gym.make("PointMaze_UMaze-v3", continuing_task=False), distance_threshold=0.45)

    :param env: a goal-conditioned environment
    :param distance_threshold: a target is an achieved goal within this Euclidean distance of the desired goal;
        None: the env's own ``distance_threshold`` (Fetch's), unless ``is_target`` is given
    :param is_target: vectorised predicate ``is_target(achieved_goal, desired_goal)`` on batches of goals (leading
        dimensions), returning a boolean array, instead of a distance threshold
    :param is_failure: predicate on the ``observation`` part of the observation: is it a failure state (w = -1 under
        every goal)? None: no failure states
    :param terminate: end the episode (``terminated=True``) at a target or a failure state; by default episodes go on,
        as in Gymnasium-Robotics' tasks
    """

    def __init__(
        self,
        env: gym.Env,
        distance_threshold: float | None = None,
        is_target: Predicate | None = None,
        is_failure: Predicate | None = None,
        terminate: bool = False,
    ):
        super().__init__(env)
        if not isinstance(env.observation_space, gym.spaces.Dict) or not {"achieved_goal", "desired_goal"} <= set(
            env.observation_space.spaces
        ):
            raise ValueError(
                "GoalStateQuantityWrapper wraps goal-conditioned envs (a Dict observation with achieved_goal and "
                "desired_goal); for other envs use StateQuantityWrapper"
            )
        if distance_threshold is not None and is_target is not None:
            raise ValueError("Give distance_threshold or is_target, not both")
        if distance_threshold is None and is_target is None:
            distance_threshold = getattr(env.unwrapped, "distance_threshold", None)
            if distance_threshold is None:
                raise ValueError(
                    f"{env.unwrapped.__class__.__name__} has no distance_threshold: say when a goal is reached with "
                    "distance_threshold=... or is_target=lambda achieved_goal, desired_goal: ..."
                )
        for name, predicate in (("is_target", is_target), ("is_failure", is_failure)):
            if predicate is not None and not callable(predicate):
                raise TypeError(f"{name} must be a callable predicate, got {predicate!r}")
        self.distance_threshold = distance_threshold
        self.is_target = is_target
        self.is_failure = is_failure
        self.terminate = terminate

    def compute_state_quantity(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> np.ndarray:
        """
        w of the goals alone, for batches of them (leading dimensions): +1 where the achieved goal reaches the desired
        goal, 0 elsewhere. Failures depend on the observation, not the goals: ``step`` reports them.
        """
        achieved_goal, desired_goal = np.asarray(achieved_goal), np.asarray(desired_goal)
        if self.is_target is not None:
            reached = np.asarray(self.is_target(achieved_goal, desired_goal), dtype=bool)
        else:
            reached = np.linalg.norm(achieved_goal - desired_goal, axis=-1) <= self.distance_threshold
        return reached.astype(np.float32)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        w = int(self.compute_state_quantity(obs["achieved_goal"], obs["desired_goal"]))
        if self.is_failure is not None and bool(self.is_failure(obs["observation"])):
            w = -1
        info = {**info, STATE_QUANTITY_KEY: w, "is_success": bool(info.get("is_success", w == 1))}
        if self.terminate and w != 0:
            terminated = True
        return obs, reward, terminated, truncated, info
