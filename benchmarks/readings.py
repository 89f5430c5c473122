"""
RFPG with its fixed readings of the paper as keyword arguments, so that an ablation or the paper's own reading can
switch them off: the zoo's ``rfpg_ablation`` algorithm (the ``paper`` variant of ``benchmarks/hyperparams/rfpg.yml``,
the goal suites' ``rfpg_goals_learned_w`` arm) and ``benchmarks/studies/ablation.py``. With no keyword argument it is RFPG.
"""

from typing import Any

import numpy as np

from sb3_rfpg import RFPG
from sb3_rfpg.waypoints import time_limit

# RFPG's fixed readings (its class attributes) and what they are in RFPG
READINGS = {
    "outcome_bound": True,
    "residual_noise": True,
    "explore_until_outcome": True,
    "imagined_goal_w": True,
    "improvement_batch_size": 64,
    "improvement_coef": 1.0,
}
# The paper's own readings: no outcome bound, P's mean next state, epsilon-greedy from the first step
PAPER_READINGS = {"outcome_bound": False, "residual_noise": False, "explore_until_outcome": False}


def split_readings(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """RFPG's keyword arguments and the readings among ``kwargs``, apart."""
    readings = {key: value for key, value in kwargs.items() if key in READINGS}
    return {key: value for key, value in kwargs.items() if key not in READINGS}, readings


def rules_from_time_limit(limit: int) -> tuple[float, int]:
    """
    gamma and the longest hold of a random action for episodes of at most ``limit`` steps: a target at the time
    limit's distance keeps e^-2 of its value (gamma = 1 - 2 / T, within [0.95, 0.99]), and a random action is held for
    at most a tenth of an episode (within [1, 100] steps).
    """
    return float(np.clip(1.0 - 2.0 / limit, 0.95, 0.99)), int(np.clip(limit // 10, 1, 100))


class AblatedRFPG(RFPG):
    """
    ``RFPG`` whose fixed readings of the paper (``READINGS``) are also keyword arguments, set on the instance before
    the model is built (and saved with it).

    :param args: ``RFPG``'s positional arguments
    :param waypoints_in_training: with ``waypoints=True``, the actions of training head for the waypoints too
        (``WaypointPlanner``'s ``in_training``), not only the deterministic ones
    :param time_limit_rules: derive ``gamma`` and ``random_action_repeat`` from the env's time limit T
        (``rules_from_time_limit``), in place of the keyword arguments
    :param gamma_from_time_limit: derive ``gamma`` alone from it
    :param kwargs: ``RFPG``'s keyword arguments and any of ``READINGS``
    """

    def __init__(
        self,
        *args: Any,
        waypoints_in_training: bool = False,
        time_limit_rules: bool = False,
        gamma_from_time_limit: bool = False,
        **kwargs: Any,
    ):
        kwargs, readings = split_readings(kwargs)
        for key, value in readings.items():
            setattr(self, key, value)
        self.waypoints_in_training = waypoints_in_training
        self.time_limit_rules = time_limit_rules
        self.gamma_from_time_limit = gamma_from_time_limit
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        if self.time_limit_rules or self.gamma_from_time_limit:
            limit = time_limit(self.env)
            if limit is not None:
                self.gamma, held = rules_from_time_limit(limit)
                if self.time_limit_rules:
                    self.random_action_repeat = held
                if self.verbose >= 1:
                    repeat = self.random_action_repeat
                    print(f"RFPG: time limit {limit}: gamma {self.gamma:.3f}, random actions held up to {repeat} steps")
        super()._setup_model()

    def _create_aliases(self) -> None:
        super()._create_aliases()
        if self.planner is not None:
            self.planner.in_training = self.waypoints_in_training
