"""Presets of RFPG's keyword arguments."""

from typing import Any


def paper_hyperparams() -> dict[str, Any]:
    """
    RFPG's keyword arguments for Algorithm 1 as the paper writes it, a new dict: ``RFPG("MlpPolicy", env,
    **paper_hyperparams())``. One-step value targets (eq. 5 with H = 1), gamma 0.9 (§4.1), one value network whose
    input is the observation alone, plain epsilon-greedy exploration, every network updated at every env step, eq. 4
    alone as the actor loss (docs/algorithm.md, "Defaults", compares the two). RFPG's fixed readings of the paper (the
    class docstring) stay; ``benchmarks/studies/ablation.py``'s ``paper`` arm switches them off too.
    """
    return dict(
        gamma=0.9,
        train_freq=1,
        policy_delay=1,
        horizon=1,
        target_batch_size=0,
        n_action_samples=0,
        random_action_repeat=1,
        target_policy_noise=0.0,
        policy_kwargs=dict(n_values=1, features_extractor_kwargs=dict(n_frequencies=0)),
    )
