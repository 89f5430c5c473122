"""
The random actions of Algorithm 1 line 6, held for a while (temporally-extended epsilon-greedy), and the outcomes of
training so far, which decide when epsilon-greedy starts and which actor acts deterministically.
"""

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.preprocessing import get_action_dim

from sb3_rfpg.buffers import read_state_quantities


def stored_outcomes(infos: list[dict[str, Any]], dones: np.ndarray, relabels: bool) -> tuple[bool, bool]:
    """
    Whether one env step stores an outcome (a state with w != 0) and a target (w = +1).

    :param relabels: the replay buffer relabels goals, which makes a target of every complete episode's end
    """
    if relabels:
        done = bool(dones.any())
        return done, done
    state_quantities = read_state_quantities(infos)
    return bool((state_quantities != 0).any()), bool((state_quantities == 1).any())


def deploys_target(predict_with_target: bool | None, target_known: bool, goal_task: bool) -> bool:
    """
    Whether deterministic actions come from A-target: as ``predict_with_target`` says, or (None) on a goal-conditioned
    task always and elsewhere until a target is known.
    """
    if predict_with_target is None:
        return goal_task or not target_known
    return predict_with_target


class HeldRandomActions:
    """
    epsilon-greedy whose random actions are held: each step, with probability epsilon, an env that holds no random
    action starts a uniformly random one, held for a duration drawn from a zeta distribution up to ``max_repeat`` steps
    (temporally-extended epsilon-greedy, Dabney et al., 2021); ``max_repeat=1`` is plain epsilon-greedy.

    :param action_space: the env's action space
    :param max_repeat: the longest that a random action is held, in steps
    """

    def __init__(self, action_space: spaces.Box, max_repeat: int):
        self.action_space = action_space
        self.max_repeat = max_repeat
        self.steps_left = np.zeros(0, dtype=np.int64)
        self.actions = np.zeros(0)

    def sample(self, n_envs: int, exploration_rate: float) -> tuple[np.ndarray, np.ndarray]:
        """
        :return: which envs act randomly this step, shape (n_envs,), and the random actions of all envs (in the env's
            units; those of the other envs are stale), shape (n_envs, action_dim)
        """
        if len(self.steps_left) != n_envs:
            self.steps_left = np.zeros(n_envs, dtype=np.int64)
            self.actions = np.zeros((n_envs, get_action_dim(self.action_space)), dtype=self.action_space.dtype)
        start = (self.steps_left == 0) & (np.random.random(n_envs) < exploration_rate)
        if start.any():
            self.actions[start] = np.array([self.action_space.sample() for _ in range(int(start.sum()))])
            durations = np.random.zipf(2.0, size=int(start.sum())) if self.max_repeat > 1 else 1
            self.steps_left[start] = np.minimum(durations, self.max_repeat)
        explore = self.steps_left > 0
        self.steps_left[explore] -= 1
        return explore, self.actions

    def replace(
        self,
        actions: np.ndarray,
        buffer_actions: np.ndarray,
        explore: np.ndarray,
        random_actions: np.ndarray,
        scale_action: Callable[[np.ndarray], np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        The actions of a step with each exploring env's taken by its random action.

        :param actions: the actions to take, in the env's units, shape (n_envs, action_dim)
        :param buffer_actions: the same actions as the replay buffer stores them (scaled to [-1, 1])
        :param explore: which envs act randomly, and ``random_actions``: their actions, as ``sample`` returns them
        :param scale_action: maps actions in the env's units to the buffer's
        :return: the actions to take and to store
        """
        if not explore.any():
            return actions, buffer_actions
        explore = explore[:, None]
        return np.where(explore, random_actions, actions), np.where(explore, scale_action(random_actions), buffer_actions)
