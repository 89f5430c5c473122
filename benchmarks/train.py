"""Train any zoo algorithm, RFPG included, on the lakes: ``rl_zoo3.train`` with RFPG registered.

Every zoo flag works. The configs are in ``benchmarks/hyperparams/`` (one file per algorithm, keyed by env id)::

    python -m benchmarks.train --algo rfpg --env ContinuousFrozenLake-v0 -conf benchmarks/hyperparams/rfpg.yml \\
        --seed 0 -n 2000 --eval-freq 500 --eval-env-kwargs start:"'fixed'" --num-threads 1 -f logs

``--variant NAME`` trains with the entry of the file's ``variants`` section of that name instead (another reward
design, exploration or family of tasks)::

    python -m benchmarks.train --algo ddpg --env ContinuousFrozenLake-v0 --variant shaped

The configs train from random starts (``env_kwargs: {start: random}``). The zoo builds its evaluation env with
``--eval-env-kwargs`` when given, else with ``--env-kwargs`` when given, else with the env's own defaults
(the yml's ``env_kwargs`` are not used): pass ``--eval-env-kwargs start:"'fixed'"`` to be explicit, as
``benchmarks.suite`` does. Values of ``--env-kwargs``, ``--eval-env-kwargs`` and ``-params`` are Python
expressions: strings need inner quotes. Hyperparameter search (``-optimize``) samples RFPG's gamma,
learning_rate, batch_size, tau, exploration_rate and net_arch (``benchmarks.zoo.sample_rfpg_params``);
workers share a study through ``--storage path.log`` (an Optuna journal file) and ``--study-name``.

Without ``-conf``, the config is this project's ``benchmarks/hyperparams/<algo>.yml`` when it has an entry for the
env (RFPG on any of our ids, DDPG, TD3 and SAC on the lakes), else the zoo's own, as for ``--algo ppo --env CartPole-v1``.
"""

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import yaml
from rl_zoo3.train import train

from benchmarks.zoo import HYPERPARAMS, file_entries, run_with_argv


def _config_args(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    """The zoo arguments that pick a config (``--algo``, ``--env``, ``-conf``, ``--variant``), and the others."""
    parser = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("-conf", "--conf-file", default=None)
    parser.add_argument("--variant", default=None)
    return parser.parse_known_args(argv)


def with_default_config(argv: Sequence[str]) -> list[str]:
    """
    ``argv`` with ``-conf benchmarks/hyperparams/<algo>.yml`` added when it sets no config and that file has an entry
    for the env; unchanged otherwise.
    """
    args = list(argv)
    known, _ = _config_args(args)
    config = HYPERPARAMS / f"{known.algo}.yml"
    if known.conf_file is None and config.is_file() and known.env in file_entries(config):
        args += ["-conf", str(config)]
    return args


def with_variant(argv: Sequence[str], folder: Path) -> list[str]:
    """
    ``argv`` without ``--variant NAME``, and with ``-conf`` a file in ``folder`` that holds the env's entry of the
    config's variant (of ``-conf``, else of ``benchmarks/hyperparams/<algo>.yml``) in the zoo's format; unchanged
    without ``--variant``.

    :raises SystemExit: with what to pass instead, if the config has no such variant or no entry for the env
    """
    known, rest = _config_args(list(argv))
    if known.variant is None:
        return list(argv)
    config = Path(known.conf_file) if known.conf_file is not None else HYPERPARAMS / f"{known.algo}.yml"
    try:
        entries = file_entries(config, known.variant)
    except KeyError as error:
        raise SystemExit(error.args[0]) from error
    if known.env not in entries:
        raise SystemExit(f"The variant {known.variant!r} of {config} has no entry for {known.env}: {', '.join(entries)}")
    entry_file = folder / f"{known.algo}_{known.variant}.yml"
    entry_file.write_text(yaml.safe_dump({known.env: entries[known.env]}, sort_keys=False))
    return ["--algo", known.algo, "--env", known.env, "-conf", str(entry_file), *rest]


def main(argv: Sequence[str] | None = None) -> None:
    """
    :param argv: the command line arguments, without the program name; ``None`` reads ``sys.argv``
    """
    with tempfile.TemporaryDirectory() as folder:
        args = with_variant(sys.argv[1:] if argv is None else argv, Path(folder))
        run_with_argv(train, with_default_config(args))


if __name__ == "__main__":
    main()
