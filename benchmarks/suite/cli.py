"""Run a benchmark suite, algorithms x env ids x seeds, through the zoo entry point ``benchmarks.train``, and report it.

Each run is a Ray task with one CPU that runs ``python -m benchmarks.train ...`` (one torch thread) as a subprocess.
By default the suite starts a local Ray with ``--jobs`` CPUs, on 127.0.0.1 only; ``--address HOST:PORT`` (or ``auto``)
sends the same tasks to a running Ray cluster whose nodes share ``--output`` (see the README). Every run on a lake
trains from random starts (the configs in ``benchmarks/hyperparams/``) and is evaluated by the zoo's ``EvalCallback``
from the fixed start with the sparse reward r = w. A finished run leaves ``result.json`` in its folder: a rerun skips
it, and redoes a run that was killed, lost with its Ray worker, or whose settings changed.

A suite trains in a folder of its own, ``benchmarks/results/local/<suite>/`` (git ignores it), and then prints its rows
beside the committed ones of ``benchmarks/results/<suite>/``, with whether each falls within the committed confidence
interval (``comparison.md``). ``--committed`` writes to the committed folder instead, where the records of finished
runs (``evaluations/*.json``, whose logs ``runs/`` are not committed) stand for their runs, also those of the other
committed suites: the maintainers' way to run a suite a piece at a time. The runner writes ``summary.md``,
``learning_curves.png``, ``value_map.png`` (when RFPG is in the suite), ``evaluations/*.csv`` and ``*.json`` (each
run's record: see ``results``) and ``runs/`` (the zoo's log folders, not committed)::

    python -m benchmarks.suite --suite quick --jobs 2        # make bench: trains afresh, compares with the committed rows
    python -m benchmarks.suite --suite quick --committed --report-only   # rebuild the committed report from its records
    python -m benchmarks.suite --suite paper --jobs 2        # about an hour on 2 cores
    python -m benchmarks.suite --suite rewards --jobs 2      # claim (2): DDPG under seven reward designs
    python -m benchmarks.suite --suite rewards_sac --jobs 2  # claim (2): SAC under the same seven
    python -m benchmarks.suite --suite buffers --jobs 2      # claim (3): small and large experience pools
    python -m benchmarks.suite --suite gym --jobs 2          # reward-free MountainCar and CartPole
    python -m benchmarks.suite --suite horizon --jobs 2      # both lakes: RFPG against the hand-shaped DDPG
    python -m benchmarks.suite --suite random_lakes --jobs 2 # 20 unseen generate_random_map lakes
    python -m benchmarks.suite --suite mountain_car --jobs 2 # RFPG's defaults on MountainCar
    python -m benchmarks.suite --suite quick --n-timesteps 2000 --output /tmp/quick   # a shorter try
    python -m benchmarks.suite --suite quick --report-only   # rewrite the report of your own runs
    python -m benchmarks.suite --suite baselines_her --committed # a piece of the baselines suite (BASELINE_PIECES)
    python -m benchmarks.suite --suite baselines --committed --report-only   # every baseline's row, from the pieces' runs
    python -m benchmarks.suite --suite baselines --committed --algos crossq   # one row of a suite; the report has them all
    python -m benchmarks.suite --suite goals --env-ids FetchReach-v4   # the runs of one task
    python -m benchmarks.suite --suite horizon --committed --algos rfpg --rerun   # RFPG's committed runs again, current code
    python -m benchmarks.suite --suite paper --address HOST:PORT --output /shared/results   # on a Ray cluster
"""

import argparse
import os
import shutil
import sys
from pathlib import Path

from benchmarks.suite.compare import comparison_markdown, expected_seconds
from benchmarks.suite.registry import LOCAL_RESULTS, RESULTS, SUITES, plan
from benchmarks.suite.report import report
from benchmarks.suite.results import collect_records, is_done, recorded
from benchmarks.suite.runner import copy_finished, execute


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", choices=sorted(SUITES), default="quick")
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count(), help="runs in parallel on the local Ray (default: the number of CPUs)"
    )
    parser.add_argument(
        "--address",
        default=None,
        help="a running Ray cluster, HOST:PORT or auto, to run on as many runs at a time as it has CPUs "
        "(default: a local Ray with --jobs CPUs, on 127.0.0.1 only)",
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help="results folder (default: benchmarks/results/local/<suite>, or with --committed benchmarks/results/<suite>)",
    )
    parser.add_argument(
        "--committed",
        action="store_true",
        help="write to the committed results, benchmarks/results/<suite>, where the records of finished runs stand for "
        "them, also those of the other committed suites (without it no record stands for a run: every run trains)",
    )
    parser.add_argument("--n-timesteps", type=int, default=None, help="override the training steps of every run")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="override the suite's seeds")
    parser.add_argument("--progress-interval", type=float, default=15.0, help="seconds between progress lines")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="train nothing: write the report again from the output folder's finished runs, read from their logs or, "
        "where the logs are gone, from their records",
    )
    parser.add_argument(
        "--algos",
        nargs="+",
        default=None,
        help="run only these algorithms of the suite (keys of benchmarks/suite/registry.py's ALGORITHMS); the report "
        "still covers every run of the suite that has finished",
    )
    parser.add_argument(
        "--env-ids",
        nargs="+",
        default=None,
        help="run only these env ids or tasks of the suite; the report still covers every run of the suite that has finished",
    )
    parser.add_argument(
        "--rerun",
        action="store_true",
        help="train the selected runs again, though a finished run or a record of the same settings stands for them "
        "(a record holds the config, not the code: rerun after a change of the algorithm)",
    )
    args = parser.parse_args(argv)
    if args.rerun and args.report_only:
        parser.error("--rerun trains runs and --report-only trains none: give one of them")

    suite = SUITES[args.suite]
    unknown = sorted(set(args.algos or ()) - set(suite.algorithms))
    if unknown:
        parser.error(f"suite {args.suite!r} has no algorithm {', '.join(unknown)}; it has {', '.join(suite.algorithms)}")
    unknown = sorted(set(args.env_ids or ()) - set(suite.env_ids))
    if unknown:
        parser.error(f"suite {args.suite!r} has no env id {', '.join(unknown)}; it has {', '.join(suite.env_ids)}")
    committed = (RESULTS / args.suite).resolve()
    output = (args.output or (committed if args.committed else LOCAL_RESULTS / args.suite)).resolve()
    output.mkdir(parents=True, exist_ok=True)
    runs = plan(suite, args.n_timesteps, tuple(args.seeds) if args.seeds else None)
    selected = [
        run
        for run in runs
        if (args.algos is None or run.key in args.algos) and (args.env_ids is None or run.env_id in args.env_ids)
    ]
    jobs = max(args.jobs or 1, 1)
    # Where the committed results are written, the committed suites share their identical runs and records
    others = [RESULTS / name for name in SUITES] if args.committed else []
    if args.rerun:
        for run in selected:
            shutil.rmtree(run.folder(output), ignore_errors=True)
    # A run whose logs are gone is done if its record stands for it: with --committed (its record here or in another
    # committed suite, copied here for the report), or for the report alone
    from_records = [
        run
        for run in runs
        if not (args.rerun and run in selected) and (args.committed or args.report_only) and recorded(run, output, others)
    ]
    if from_records:
        print(f"{len(from_records)} runs of the suite done before: their records stand for them (evaluations/)", flush=True)
    todo = [run for run in selected if run not in from_records]
    if others:
        # The report covers the runs that other suites have finished too, also those that --algos leaves out: copied, as
        # a run of the suite copies them; a run that --rerun trains again is never copied
        copied = [
            run
            for run in runs
            if not (args.rerun and run in selected) and not is_done(run, output) and copy_finished(run, output, others)
        ]
        if copied:
            print(f"{len(copied)} runs finished by other suites: copied from their identical runs", flush=True)
    # The committed rows: what a run elsewhere is compared with, and the time per step that its runs are expected to take
    reference = collect_records(plan(suite), committed)
    failed = []
    if not args.report_only:
        unfinished = [run for run in todo if not is_done(run, output)]
        seconds, unknown = expected_seconds(unfinished, reference, jobs)
        if unfinished and seconds > 0:
            without = f" ({unknown} runs without a committed record not counted)" if unknown else ""
            print(
                f"Expected: about {seconds / 60:.0f} min for {len(unfinished)} runs, {jobs} at a time, at the committed "
                f"runs' s / 1000 steps{without}",
                flush=True,
            )
        failed = execute(todo, output, jobs, args.progress_interval, args.address, [] if args.rerun else others)
    command = " ".join(["python -m benchmarks.suite", *(sys.argv[1:] if argv is None else argv)])
    print(report(args.suite, suite, runs, output, jobs, command, args.address))
    print(f"Written to {output}")
    if reference and output != committed:
        comparison = comparison_markdown(args.suite, collect_records(runs, output), reference, committed)
        (output / "comparison.md").write_text(comparison)
        print(comparison)
    if failed:
        sys.exit(f"{len(failed)} runs failed: {', '.join(run.name for run in failed)}; rerun to retry them")
