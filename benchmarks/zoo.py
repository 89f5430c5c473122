"""Plug RFPG into the RL Zoo (rl_zoo3) as a library: its algorithm table and its Optuna sampler.

``benchmarks.train`` and ``benchmarks.enjoy`` call :func:`register_rfpg` before handing over to the zoo, so that
every zoo flag works with ``--algo rfpg``. Importing this module also registers the lake environments and
Gymnasium-Robotics' tasks.
"""

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import optuna
import yaml
from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER, convert_offpolicy_params
from rl_zoo3.utils import ALGOS

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from benchmarks.readings import AblatedRFPG
from sb3_rfpg import RFPG

try:
    # Gymnasium-Robotics' goal tasks (FetchReach-v4, PointMaze_UMaze-v3, ...), which the zoo does not import itself
    import gymnasium as gym
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
except ImportError:  # the bench extra is not installed
    pass

HYPERPARAMS = Path(__file__).parent / "hyperparams"
# The section of an algorithm's file that holds its variants, each a mapping of env ids to entries as the file's own
VARIANTS = "variants"


def config_path(config: str) -> Path:
    """The file of a config, ``<algo>`` or ``<algo>_<variant>``: ``benchmarks/hyperparams/<algo>.yml``."""
    return HYPERPARAMS / f"{config.partition('_')[0]}.yml"


def file_entries(path: Path, variant: str = "") -> dict[str, dict[str, Any]]:
    """
    The entries, keyed by env id, of a hyperparameter file: its own (the RL Zoo's format), or with ``variant`` those of
    its ``variants`` section under that name.

    :raises KeyError: if the file has no such variant, with the variants it has
    """
    entries = yaml.safe_load(path.read_text()) or {}
    variants = entries.pop(VARIANTS, {})
    if not variant:
        return entries
    if variant not in variants:
        raise KeyError(f"{path} has no variant {variant!r}; its variants: {', '.join(sorted(variants)) or 'none'}")
    return variants[variant]


def config_entries(config: str) -> dict[str, dict[str, Any]]:
    """The entries, keyed by env id, of a config: ``<algo>`` those of ``<algo>.yml``, ``<algo>_<variant>`` its variant's."""
    return file_entries(config_path(config), config.partition("_")[2])


def sample_rfpg_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """
    Sampler for RFPG hyperparams, in the style of ``rl_zoo3.hyperparams_opt.sample_td3_params``.

    :param trial: the Optuna trial
    :param n_actions: action dimension (unused: RFPG's exploration is epsilon-greedy, not action noise)
    :param n_envs: number of environments (unused)
    :param additional_args: the zoo's extra arguments (unused: RFPG does not support HER)
    :return: RFPG keyword arguments
    """
    # The value of a state decays as gamma ** (steps to the goal): 0.9 to 0.99 spans 20 to 100 steps
    one_minus_gamma = trial.suggest_float("one_minus_gamma", 0.01, 0.1, log=True)
    # From 2**6=64 to 2**9=512
    batch_size_pow = trial.suggest_int("batch_size_pow", 6, 9)
    learning_rate = trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True)
    # Polyak coeff of A-target and G-target
    tau = trial.suggest_float("tau", 0.001, 0.05, log=True)
    exploration_rate = trial.suggest_float("exploration_rate", 0.0, 0.5)
    net_arch = trial.suggest_categorical("net_arch", ["small", "medium"])

    trial.set_user_attr("gamma", 1 - one_minus_gamma)
    trial.set_user_attr("batch_size", 2**batch_size_pow)

    return convert_offpolicy_params(
        {
            "one_minus_gamma": one_minus_gamma,
            "batch_size_pow": batch_size_pow,
            "learning_rate": learning_rate,
            "tau": tau,
            "exploration_rate": exploration_rate,
            "net_arch": net_arch,
        }
    )


def register_rfpg() -> None:
    """
    Add RFPG to the zoo's ``ALGOS``, ``HYPERPARAMS_SAMPLER`` and ``HYPERPARAMS_CONVERTER`` (idempotent), and
    ``rfpg_ablation``: RFPG whose fixed readings of the paper are keyword arguments (``benchmarks.readings``).
    """
    for name, algorithm in (("rfpg", RFPG), ("rfpg_ablation", AblatedRFPG)):
        ALGOS[name] = algorithm
        HYPERPARAMS_SAMPLER[name] = sample_rfpg_params
        # Converts a stored trial's parameters back to keyword arguments (``--trial-id``)
        HYPERPARAMS_CONVERTER[name] = convert_offpolicy_params


def run_with_argv(entry_point: Callable[[], Any], argv: Sequence[str] | None) -> None:
    """
    Register RFPG, then call a zoo entry point that parses ``sys.argv``, with ``argv`` in its place.

    :param entry_point: ``rl_zoo3.train.train`` or ``rl_zoo3.enjoy.enjoy``
    :param argv: the command line arguments, without the program name; ``None`` keeps ``sys.argv``
    """
    register_rfpg()
    saved_argv = sys.argv
    if argv is not None:
        sys.argv = [saved_argv[0], *argv]
    try:
        entry_point()
    finally:
        sys.argv = saved_argv


if __name__ == "__main__":
    # A library, not an entry point: say which modules are
    sys.exit(
        "benchmarks.zoo is the library that registers RFPG with the RL Zoo; it runs nothing. Use python -m "
        "benchmarks.train (training, every rl_zoo3.train flag), python -m benchmarks.enjoy (running a trained agent) "
        "or python -m benchmarks.suite (the benchmark suites)."
    )
