"""
The settings that RFPG derives from the length of the env's episodes, where the caller leaves them at None
(``docs/research/defaults.md``, "The discount and the holds from the time limit"):

- ``gamma = 1 - 2 / T`` within [0.95, 0.99], for a time limit of T steps: a target at the time limit's distance keeps
  e^-2 of its value. Below 200 steps it is less than 0.99, so that a target a few steps away stands out from one at
  the far end of the episode.
- on a goal-conditioned task, ``gamma = d / (d + 1)`` within the same range, with ``d = T / 10``: a goal d steps away
  is worth gamma^d, and a step towards it gains (1 - gamma) gamma^d, most at this gamma. Beyond T / 15 steps a waypoint
  takes over (``sb3_rfpg.waypoints``), so d covers the farthest that G has to tell steps apart.
- random actions held for at most ``T / 10`` steps on a goal-conditioned task, whose relabelled goals make a target of
  wherever the held actions lead; up to 100 steps elsewhere, where a long hold is what finds a rare target.

An env without a time limit gets 0.99 and holds of up to 100 steps.
"""

from typing import NamedTuple

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from sb3_rfpg.features import is_goal_space

GAMMA_RANGE = (0.95, 0.99)
# The longest hold of a random action: its share of the episode on a goal-conditioned task, and its bound
HOLD_SHARE, LONGEST_HOLD = 1 / 10, 100


def time_limit(env: VecEnv | None) -> int | None:
    """
    The time limit of ``env``'s episodes: its spec's ``max_episode_steps``, or a ``TimeLimit`` wrapper's on an env
    without a spec (None where it has neither).
    """
    if env is None:
        return None
    spec = env.get_attr("spec", indices=0)[0]
    if spec is not None and spec.max_episode_steps is not None:
        return int(spec.max_episode_steps)
    # has_attr first: a SubprocVecEnv's worker does not survive get_attr of a missing attribute
    if not env.has_attr("_max_episode_steps"):
        return None
    limit = env.get_attr("_max_episode_steps", indices=0)[0]
    return None if limit is None else int(limit)


def discount_for(limit: int | None) -> float:
    """gamma for episodes of at most ``limit`` steps: ``1 - 2 / limit`` within ``GAMMA_RANGE`` (its top without one)."""
    if limit is None:
        return GAMMA_RANGE[1]
    return float(np.clip(1.0 - 2.0 / limit, *GAMMA_RANGE))


def goal_discount_for(limit: int | None) -> float:
    """
    gamma for a goal-conditioned task whose episodes last at most ``limit`` steps: ``d / (d + 1)`` for the longest
    hold d (a tenth of the time limit), within ``GAMMA_RANGE``: 0.95 up to 190 steps, 0.952 at 200, 0.968 at 300,
    0.984 at 600 (its top without a time limit).
    """
    if limit is None:
        return GAMMA_RANGE[1]
    distance = longest_hold_for(limit, goal_task=True)
    return float(np.clip(distance / (distance + 1), *GAMMA_RANGE))


def longest_hold_for(limit: int | None, goal_task: bool) -> int:
    """
    The longest hold of a random action: a tenth of the time limit on a goal-conditioned task (within [1, 100] steps),
    100 steps elsewhere or without a time limit.
    """
    if not goal_task or limit is None:
        return LONGEST_HOLD
    return int(np.clip(int(limit * HOLD_SHARE), 1, LONGEST_HOLD))


class EpisodeSettings(NamedTuple):
    """gamma and the longest hold of a random action, with what was derived from the time limit (for the log line)."""

    gamma: float
    random_action_repeat: int
    derived: str | None


def settings_from_time_limit(
    env: VecEnv | None, gamma: float | None, random_action_repeat: int | None, verbose: int = 0
) -> EpisodeSettings:
    """
    The caller's ``gamma`` and ``random_action_repeat``, each derived from ``env``'s time limit where it is None (and
    both from whether its observations are a ``GoalEnv``'s); with ``verbose >= 1`` a line says what was derived.
    """
    limit = time_limit(env)
    goal_task = env is not None and is_goal_space(env.observation_space)
    picked = []
    if gamma is None:
        gamma = goal_discount_for(limit) if goal_task else discount_for(limit)
        picked.append(f"gamma {gamma:.3f}")
    if random_action_repeat is None:
        random_action_repeat = longest_hold_for(limit, goal_task)
        held = "not held (plain epsilon-greedy)" if random_action_repeat == 1 else f"held up to {random_action_repeat} steps"
        picked.append(f"random actions {held}")
    derived = None
    if picked:
        derived = f"{'time limit ' + str(limit) if limit is not None else 'no time limit'}: {', '.join(picked)}"
        if verbose >= 1:
            print(f"RFPG: {derived}")
    return EpisodeSettings(gamma, random_action_repeat, derived)
