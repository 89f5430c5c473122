"""
RFPG with its fixed readings of the paper as keyword arguments, so that an ablation or the paper's own reading can
switch them off: the zoo's ``rfpg_ablation`` algorithm (the ``paper`` variant of ``benchmarks/hyperparams/rfpg.yml``,
the goal suites' ``rfpg_goals_learned_w`` arm) and ``benchmarks/studies/ablation.py``. With no keyword argument it is RFPG.
"""

from typing import Any

from sb3_rfpg import RFPG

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
    :param waypoints_in_training: with ``waypoints=True``, the actions of training head for the waypoints too
        (``WaypointPlanner``'s ``in_training``), not only the deterministic ones
    :param kwargs: ``RFPG``'s keyword arguments and any of ``READINGS``
    """

    def __init__(self, *args: Any, waypoints_in_training: bool = False, **kwargs: Any):
        kwargs, readings = split_readings(kwargs)
        for key, value in readings.items():
            setattr(self, key, value)
        self.waypoints_in_training = waypoints_in_training
        super().__init__(*args, **kwargs)

    def _create_aliases(self) -> None:
        super()._create_aliases()
        if self.planner is not None:
            self.planner.in_training = self.waypoints_in_training
