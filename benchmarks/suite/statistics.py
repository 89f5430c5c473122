"""Aggregate statistics over seeds with rliable: the interquartile mean and its stratified bootstrap CI."""

import warnings

import numpy as np

from benchmarks.suite.registry import BOOTSTRAP_REPS


def iqm_with_ci(scores: np.ndarray) -> tuple[float, float, float]:
    """IQM of ``scores`` (n_runs, n_tasks) and its 95 % stratified bootstrap CI (rliable)."""
    from rliable import library, metrics

    with warnings.catch_warnings():
        # arch 7 warns that rliable seeds it with a RandomState
        warnings.simplefilter("ignore", FutureWarning)
        point, interval = library.get_interval_estimates(
            {"scores": scores},
            lambda x: np.array([metrics.aggregate_iqm(x)]),
            reps=BOOTSTRAP_REPS,
            random_state=np.random.RandomState(0),
        )
    return float(point["scores"][0]), float(interval["scores"][0, 0]), float(interval["scores"][1, 0])
