"""Run a trained agent, RFPG included: ``rl_zoo3.enjoy`` with RFPG registered.

::

    python -m benchmarks.enjoy --algo rfpg --env ContinuousFrozenLake-v0 -f logs --no-render -n 500

The agent starts from the fixed start, as in the benchmark's evaluations: without ``--env-kwargs``, this entry
point passes ``--env-kwargs start:"'fixed'"`` (the zoo would otherwise use the training config's random starts).
With ``--env-kwargs``, the zoo's rule applies: those keys on top of the training config's ``env_kwargs``.
"""

import sys
from collections.abc import Sequence

from rl_zoo3.enjoy import enjoy

from benchmarks.zoo import run_with_argv


def main(argv: Sequence[str] | None = None) -> None:
    """
    :param argv: the command line arguments, without the program name; ``None`` reads ``sys.argv``
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if "--env-kwargs" not in args:
        args += ["--env-kwargs", "start:'fixed'"]
    run_with_argv(enjoy, args)


if __name__ == "__main__":
    main()
