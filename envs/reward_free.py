"""
Reward-free variants of Gymnasium's own tasks: the env is unchanged, and a
:class:`sb3_rfpg.StateQuantityWrapper` says which states are targets (w = 1) and failures (w = -1).

The env's reward passes through, so that the stock algorithms train on it and RFPG, which never reads it,
can be compared with them on the same env id. Each ``make_*`` function is the entry point of one registered id
(see ``sb3_rfpg_envs/__init__.py``); its keyword arguments go to the Gymnasium env.
"""

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control.cartpole import CartPoleEnv
from gymnasium.envs.classic_control.continuous_mountain_car import Continuous_MountainCarEnv

from sb3_rfpg import StateQuantityWrapper

# Where MountainCarContinuous-v0 ends an episode: the flag on the right hill
MOUNTAIN_CAR_GOAL_POSITION = 0.45


def reached_flag(obs: np.ndarray) -> np.ndarray:
    """Target of the mountain car: position >= 0.45 (vectorised)."""
    return obs[..., 0] >= MOUNTAIN_CAR_GOAL_POSITION


def make_mountain_car(power: float = 0.0015, **kwargs: Any) -> gym.Env:
    """
    ``MountainCarContinuous-v0`` with the target "position >= 0.45" and no failure states.

    The env itself ends an episode at position >= 0.45 with a velocity >= ``goal_velocity`` (0 by default); a car
    that reaches 0.45 is moving right, so the target and the env's termination are the same states.

    :param power: the force of the engine at full throttle, Gymnasium's 0.0015 by default. A weaker engine needs more
        swings: with 0.001 and ``max_episode_steps=200``, rocking with the velocity (full throttle in its direction)
        reaches the flag in about 120 steps, and random actions, held or not, almost never do
    """
    env = Continuous_MountainCarEnv(**kwargs)
    env.power = power
    return StateQuantityWrapper(env, is_target=reached_flag)


class LandingOutcome(gym.Wrapper):
    """
    Reports why ``LunarLanderContinuous-v3`` ended: ``info["crashed"]`` (the body touched the ground, or the lander
    left the screen, ``|x| >= 1``) and ``info["at_rest"]`` (Box2D put the lander to sleep: it lies still). These are the
    two conditions of the env's own termination, read from the env instead of from its reward.
    """

    def _outcome(self, obs: np.ndarray) -> dict[str, bool]:
        env: Any = self.unwrapped  # gymnasium.envs.box2d.lunar_lander.LunarLander
        return {"crashed": bool(env.game_over or abs(obs[0]) >= 1.0), "at_rest": not env.lander.awake}

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, **self._outcome(obs)}

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, **self._outcome(obs)}


def landed(obs: np.ndarray, info: dict[str, Any]) -> bool:
    """Target of the lunar lander: at rest, not crashed."""
    return bool(info["at_rest"] and not info["crashed"])


def crashed(obs: np.ndarray, info: dict[str, Any]) -> bool:
    """Failure of the lunar lander: a crash or leaving the screen."""
    return bool(info["crashed"])


def make_lunar_lander(**kwargs: Any) -> gym.Env:
    """
    ``LunarLanderContinuous-v3`` with the target "at rest and not crashed" and the failure "crashed or off screen".

    These are the env's own terminal states, with one difference: a lander that crashed and came to rest in the
    same step is a failure here, where the env gives it the landing bonus.
    """
    from gymnasium.envs.box2d.lunar_lander import LunarLander  # needs box2d

    return StateQuantityWrapper(LandingOutcome(LunarLander(continuous=True, **kwargs)), is_target=landed, is_failure=crashed)


class ContinuousPush(gym.ActionWrapper):
    """CartPole with a Box action in [-1, 1]: its sign picks the push, left (< 0) or right (> 0), as Gymnasium's
    ``CartPole-v1`` applies a push of fixed force."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def action(self, action: np.ndarray) -> int:
        return int(np.asarray(action).reshape(-1)[0] > 0)


def make_cartpole(**kwargs: Any) -> gym.Env:
    """
    ``CartPole-v1`` with a continuous push (:class:`ContinuousPush`) and only failure states: the pole falls
    past 12 degrees or the cart leaves the track, where the env ends the episode. There is no target set I:
    the task is to stay alive until the time limit, and ``info["is_success"]`` stays False (the benchmark suite
    counts an episode that reaches the time limit as a success).
    """
    cartpole = CartPoleEnv(**kwargs)

    def fell(obs: np.ndarray) -> np.ndarray:
        """Failure of the cart-pole (vectorised): the env's own termination condition."""
        return (np.abs(obs[..., 0]) > cartpole.x_threshold) | (np.abs(obs[..., 2]) > cartpole.theta_threshold_radians)

    return StateQuantityWrapper(ContinuousPush(cartpole), is_failure=fell)
