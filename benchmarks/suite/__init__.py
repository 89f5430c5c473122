"""
The benchmark suites: algorithms x env ids x seeds through the zoo entry point ``benchmarks.train``, and their report.

Run them with ``python -m benchmarks.suite`` (``cli.py`` lists the suites). The modules, by job:

- ``registry``: what is benchmarked: the env ids and tasks, the algorithms and their configs, the suites and their runs;
- ``runner``: how it runs: one Ray task per run (a subprocess of the zoo), on a local Ray or a cluster, resumable;
- ``results``: reading a run's folder (whether it finished, the zoo's evaluations and Monitor log) and its committed
  record, and collecting the records of a suite;
- ``statistics``: rliable's interquartile mean and bootstrap CIs over seeds;
- ``plots``: the figures: learning curves, RFPG's value maps, the reward designs and the performance profiles;
- ``report``: ``summary.md``, with its summary, per-seed and aggregate tables;
- ``cli``: the command line.
"""

from benchmarks.suite.cli import main
from benchmarks.suite.plots import plot_learning_curves, plot_value_maps, plot_value_maps_per_seed, value_and_prediction_error
from benchmarks.suite.registry import (
    ALGORITHMS,
    BASELINE_PIECES,
    CARTPOLE,
    FETCH_PUSH,
    FETCH_REACH,
    GOAL_ALGORITHMS,
    GOAL_LAKES,
    GOAL_TASK_STEPS,
    LAKE4,
    LAKE8,
    LAKES,
    LUNAR_LANDER,
    MOUNTAIN_CAR,
    POINT_MAZE_MEDIUM,
    POINT_MAZE_UMAZE,
    RANDOM_GOAL_LAKE,
    RANDOM_GOAL_LAKE8,
    RANDOM_LAKES,
    RESULTS,
    SMOKE_LAKE,
    SUITES,
    SURVIVAL_ENVS,
    TASKS,
    Algorithm,
    Run,
    Suite,
    Task,
    config_hash,
    plan,
    random_lake,
)
from benchmarks.suite.report import aggregate_rows, diagnosis_rows, report, summary_rows
from benchmarks.suite.results import (
    first_training_success,
    is_done,
    load_evaluations,
    load_record,
    recorded,
    run_record,
    save_record,
    steps_to_success,
    training_success,
    training_success_curve,
)
from benchmarks.suite.runner import execute
from benchmarks.suite.statistics import iqm_with_ci

__all__ = [
    "ALGORITHMS",
    "BASELINE_PIECES",
    "CARTPOLE",
    "FETCH_PUSH",
    "FETCH_REACH",
    "GOAL_ALGORITHMS",
    "GOAL_LAKES",
    "GOAL_TASK_STEPS",
    "LAKE4",
    "LAKE8",
    "LAKES",
    "LUNAR_LANDER",
    "MOUNTAIN_CAR",
    "POINT_MAZE_MEDIUM",
    "POINT_MAZE_UMAZE",
    "RANDOM_GOAL_LAKE",
    "RANDOM_GOAL_LAKE8",
    "RANDOM_LAKES",
    "RESULTS",
    "SMOKE_LAKE",
    "SUITES",
    "SURVIVAL_ENVS",
    "TASKS",
    "Algorithm",
    "Run",
    "Suite",
    "Task",
    "aggregate_rows",
    "config_hash",
    "diagnosis_rows",
    "execute",
    "first_training_success",
    "iqm_with_ci",
    "is_done",
    "load_evaluations",
    "load_record",
    "main",
    "plan",
    "plot_learning_curves",
    "plot_value_maps",
    "plot_value_maps_per_seed",
    "random_lake",
    "recorded",
    "report",
    "run_record",
    "save_record",
    "steps_to_success",
    "summary_rows",
    "training_success",
    "training_success_curve",
    "value_and_prediction_error",
]
