"""What the baselines need on Gymnasium-Robotics' goal tasks, beyond the zoo's own machinery."""

from typing import Any, SupportsFloat

import gymnasium as gym


class IsSuccessInfoWrapper(gym.Wrapper):
    """
    Copies an env's own success flag to ``info["is_success"]``, the key that SB3's ``EvalCallback`` and ``Monitor``
    read for the success rate. PointMaze and AntMaze report ``info["success"]``; Fetch already reports ``is_success``.

    :param env: a goal-conditioned env
    :param key: the env's success key
    """

    def __init__(self, env: gym.Env, key: str = "success"):
        super().__init__(env)
        self.key = key

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.key not in info:
            raise KeyError(f"IsSuccessInfoWrapper: the env's info has no {self.key!r} key (it has {sorted(info)})")
        return obs, reward, terminated, truncated, {**info, "is_success": bool(info[self.key])}
