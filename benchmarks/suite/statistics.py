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


def probability_of_improvement_with_ci(scores_x: np.ndarray, scores_y: np.ndarray) -> tuple[float, float, float]:
    """
    P(X > Y): the probability that a run of X beats a run of Y on a task, averaged over the tasks (ties count half;
    rliable's ``probability_of_improvement``, Agarwal et al., 2021), with its 95 % stratified bootstrap CI.

    :param scores_x: shape (n_runs of X, n_tasks)
    :param scores_y: shape (n_runs of Y, n_tasks)
    """
    from rliable import library, metrics

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        point, interval = library.get_interval_estimates(
            {"pair": [scores_x, scores_y]},
            lambda x, y: np.array([metrics.probability_of_improvement(x, y)]),
            reps=BOOTSTRAP_REPS,
            random_state=np.random.RandomState(0),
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

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        return library.get_interval_estimates(
            scores,
            lambda x: library.score_distributions(x, taus),
            reps=BOOTSTRAP_REPS,
            random_state=np.random.RandomState(0),
        )
