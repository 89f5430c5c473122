"""Aggregate statistics over seeds with rliable: the interquartile mean and its stratified bootstrap CI."""

import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from benchmarks.suite.registry import BOOTSTRAP_REPS

# The seed of the bootstrap resamples: a report rewritten from the same runs has the same CIs
BOOTSTRAP_SEED = 0


def _interval_estimates(scores: Mapping[str, Any], func: Callable[..., np.ndarray]) -> tuple[dict, dict]:
    """
    rliable's ``get_interval_estimates`` with ``BOOTSTRAP_REPS`` resamples drawn from ``BOOTSTRAP_SEED``.

    rliable's bootstraps draw their indices from NumPy's global generator, whatever ``random_state`` they are given, so
    it is seeded here for the call and given back its state afterwards.
    """
    from rliable import library

    state = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        with warnings.catch_warnings():
            # arch 7 warns that rliable seeds it with a RandomState
            warnings.simplefilter("ignore", FutureWarning)
            return library.get_interval_estimates(
                scores, func, reps=BOOTSTRAP_REPS, random_state=np.random.RandomState(BOOTSTRAP_SEED)
            )
    finally:
        np.random.set_state(state)


def iqm_with_ci(scores: np.ndarray) -> tuple[float, float, float]:
    """IQM of ``scores`` (n_runs, n_tasks) and its 95 % stratified bootstrap CI (rliable)."""
    from rliable import metrics

    point, interval = _interval_estimates({"scores": scores}, lambda x: np.array([metrics.aggregate_iqm(x)]))
    return float(point["scores"][0]), float(interval["scores"][0, 0]), float(interval["scores"][1, 0])


def probability_of_improvement_with_ci(scores_x: np.ndarray, scores_y: np.ndarray) -> tuple[float, float, float]:
    """
    P(X > Y): the probability that a run of X beats a run of Y on a task, averaged over the tasks (ties count half;
    rliable's ``probability_of_improvement``, Agarwal et al., 2021), with its 95 % stratified bootstrap CI.

    :param scores_x: shape (n_runs of X, n_tasks)
    :param scores_y: shape (n_runs of Y, n_tasks)
    """
    from rliable import metrics

    point, interval = _interval_estimates(
        {"pair": [scores_x, scores_y]}, lambda x, y: np.array([metrics.probability_of_improvement(x, y)])
    )
    return float(point["pair"][0]), float(interval["pair"][0, 0]), float(interval["pair"][1, 0])


def performance_profiles_with_ci(
    scores: dict[str, np.ndarray], taus: np.ndarray
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """
    Performance profiles: the fraction of runs whose score is above each threshold of ``taus``, over every task and
    seed, per algorithm, with 95 % stratified bootstrap CIs (rliable's score distributions, Agarwal et al., 2021).

    :param scores: algorithm -> scores (n_runs, n_tasks)
    :return: algorithm -> profile (len(taus),), and algorithm -> CI (2, len(taus))
    """
    from rliable import library

    return _interval_estimates(scores, lambda x: library.score_distributions(x, taus))
