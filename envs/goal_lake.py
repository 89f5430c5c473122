from typing import Any

import numpy as np
from gymnasium import spaces

from sb3_rfpg_envs.continuous_frozen_lake import ContinuousFrozenLakeEnv

GOALS = ("fixed", "random")


class GoalFrozenLakeEnv(ContinuousFrozenLakeEnv):
    """
    ## Description

    The continuous FrozenLake as a goal-conditioned task, for the baselines that use hindsight experience replay
    (SB3's ``HerReplayBuffer``). It follows Gymnasium-Robotics' ``GoalEnv`` convention: the observation is a dict of
    ``observation``, ``achieved_goal`` and ``desired_goal``, and ``compute_reward`` recomputes the reward of any
    batch of (achieved, desired) goals. The dynamics, the map, the slip and the starts are the
    ``ContinuousFrozenLakeEnv``'s. ``compute_state_quantity`` gives RFPG the w of any goal, and ``info["state_quantity"]``
    the w of each step: with ``goal="random"`` it is a goal-conditioned task for RFPG too.

    ## Observation Space

    A ``Dict`` of three ``Box(0, n, (2,))``: ``observation`` and ``achieved_goal`` are both the position (x, y);
    ``desired_goal`` is the centre of the goal cell.

    ## Rewards

    The sparse reward r = w of the lake, for the desired goal: +1 in the desired goal's cell, -1 in a hole, 0
    elsewhere. ``compute_reward(achieved_goal, desired_goal, info)`` is vectorised over leading dimensions, and
    ``step``'s reward is ``compute_reward`` of the step's goals.

    ## Episode End

    The episode ends in a hole and, with ``terminate_at_goal=True`` (the default, as the lake), in the desired goal's
    cell; the registered ids add a ``TimeLimit`` (100 steps on the 4x4 lake, 200 on the 8x8 lake).
    ``info["is_success"]`` is ``True`` exactly when the step ends in the desired goal's cell.

    With ``terminate_at_goal=False`` the episode goes on in the goal cell, as in Gymnasium-Robotics' goal tasks, and the
    agent earns +1 for each step there. That is the variant for hindsight experience replay: SB3's ``HerReplayBuffer``
    relabels rewards but keeps the stored ``done``, so with the default a relabelled goal never ends an episode while
    the desired one does, and the two disagree on what reaching a goal is worth (1 against up to 1 / (1 - gamma)).

    ## Arguments

    * ``goal``: ``"fixed"`` (default), the map's goal cell G; or ``"random"``, the centre of a uniformly drawn frozen
      cell other than the start's, new in every episode (G then counts as a frozen cell). Evaluation on the lake's
      task uses ``"fixed"``.
    * ``terminate_at_goal``: whether reaching the desired goal ends the episode (default ``True``); see Episode End.
    * every argument of ``ContinuousFrozenLakeEnv`` but ``reward`` (this env's reward is its own).
    """

    def __init__(self, goal: str = "fixed", terminate_at_goal: bool = True, **kwargs: Any):
        if "reward" in kwargs:
            raise ValueError("GoalFrozenLakeEnv has its own sparse reward (compute_reward): do not pass `reward`")
        if goal not in GOALS:
            raise ValueError(f"goal must be one of {GOALS}, got {goal!r}")
        super().__init__(**kwargs)
        self.goal = goal
        self.terminate_at_goal = bool(terminate_at_goal)
        self.desired_goal = self.goal_position.copy()
        box = spaces.Box(0.0, float(self.n), shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})
        # Goal candidates of goal="random": the frozen cells and G, but not the start cell
        candidates = np.argwhere(self.desc != b"H")[:, ::-1]
        self._goal_cells = candidates[np.any(candidates + 0.5 != self.start_position, axis=1)]

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """
        +1 where the achieved goal lies in the desired goal's cell, -1 where it lies in a hole, 0 elsewhere.

        :param achieved_goal: positions, shape ``(..., 2)``
        :param desired_goal: goal positions, shape ``(..., 2)``
        :param info: unused (the reward is a function of the goals alone)
        :return: float32 array of shape ``(...)``
        """
        achieved_goal, desired_goal = np.asarray(achieved_goal), np.asarray(desired_goal)
        reached = np.all(np.floor(achieved_goal) == np.floor(desired_goal), axis=-1)
        in_hole = self.state_quantity(achieved_goal) == -1
        return np.where(reached, 1.0, np.where(in_hole, -1.0, 0.0)).astype(np.float32)

    def compute_state_quantity(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """
        The state quantity w of eq. 3 for any batch of goals, as RFPG's ``GoalStateQuantityReplayBuffer`` recomputes it
        for relabelled goals: +1 in the desired goal's cell, -1 in a hole (whatever the goal), 0 elsewhere; the same
        numbers as ``compute_reward``.
        """
        return self.compute_reward(achieved_goal, desired_goal, info)

    def _goal_observation(self) -> dict[str, np.ndarray]:
        position, desired_goal = self.position.astype(np.float32), self.desired_goal.astype(np.float32)
        return {"observation": position, "achieved_goal": position.copy(), "desired_goal": desired_goal}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        _, info = super().reset(seed=seed, options=options)
        if self.goal == "random":
            self.desired_goal = self._goal_cells[self.np_random.integers(len(self._goal_cells))] + 0.5
        return self._goal_observation(), info

    def step(self, action: np.ndarray):
        _, _, _, truncated, info = super().step(action)
        observation = self._goal_observation()
        reward = float(self.compute_reward(observation["achieved_goal"], observation["desired_goal"], info))
        # w for the desired goal: with goal="random", the map's G is a frozen cell
        info = {**info, "state_quantity": int(reward), "is_success": reward == 1.0}
        terminated = reward < 0.0 or (reward > 0.0 and self.terminate_at_goal)
        return observation, reward, terminated, truncated, info
