"""
RFPG with its fixed readings of the paper as keyword arguments, so that an ablation or the paper's own reading can
switch them off: the zoo's ``rfpg_ablation`` algorithm (the ``paper`` variant of ``benchmarks/hyperparams/rfpg.yml``,
the goal suites' ``rfpg_goals_learned_w`` arm) and ``benchmarks/studies/ablation.py``. With no keyword argument it is RFPG.
"""

from typing import Any

from sb3_rfpg import RFPG
from sb3_rfpg.episodes import LONGEST_HOLD, discount_for, longest_hold_for, time_limit
from sb3_rfpg.features import is_goal_space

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


class AblatedRFPG(RFPG):
    """
    ``RFPG`` whose fixed readings of the paper (``READINGS``) are also keyword arguments, set on the instance before
    the model is built (and saved with it).

    :param args: ``RFPG``'s positional arguments
    :param waypoints_in_training: with waypoints (by default on a goal-conditioned task), the actions of training head
        for the waypoints too (``WaypointPlanner``'s ``in_training``), as in RFPG; False: only the deterministic ones
    :param time_limit_rules: random actions held for at most a tenth of the env's time limit on every task, as RFPG
        holds them on a goal-conditioned one (``sb3_rfpg.episodes.longest_hold_for``)
    :param gamma_from_time_limit: random actions held for up to 100 steps on every task, gamma from the time limit as
        by default: the holds that RFPG had before it derived them for goal-conditioned tasks
    :param episode_discount: on a goal-conditioned task with ``gamma=None``, gamma from the whole time limit
        (``sb3_rfpg.episodes.discount_for``, as on the other tasks) instead of a tenth of it
    :param kwargs: ``RFPG``'s keyword arguments and any of ``READINGS``
    """

    def __init__(
        self,
        *args: Any,
        waypoints_in_training: bool = True,
        time_limit_rules: bool = False,
        gamma_from_time_limit: bool = False,
        episode_discount: bool = False,
        **kwargs: Any,
    ):
        kwargs, readings = split_readings(kwargs)
        for key, value in readings.items():
            setattr(self, key, value)
        self.waypoints_in_training = waypoints_in_training
        self.time_limit_rules = time_limit_rules
        self.gamma_from_time_limit = gamma_from_time_limit
        self.episode_discount = episode_discount and kwargs.get("gamma") is None
        if gamma_from_time_limit:
            kwargs.setdefault("random_action_repeat", LONGEST_HOLD)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        if self.episode_discount and is_goal_space(self.observation_space):
            self.gamma = discount_for(time_limit(self.env))
            if self.verbose >= 1:
                print(f"RFPG: gamma {self.gamma:.3f} from the whole time limit")
        if self.time_limit_rules:
            self.random_action_repeat = longest_hold_for(time_limit(self.env), goal_task=True)
            if self.verbose >= 1:
                print(f"RFPG: random actions held up to {self.random_action_repeat} steps on every task")
        super()._setup_model()

    def _create_aliases(self) -> None:
        super()._create_aliases()
        if self.planner is not None:
            self.planner.in_training = self.waypoints_in_training
