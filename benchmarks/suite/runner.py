"""
How a suite runs: each run is a Ray task with one CPU that starts the zoo entry point ``python -m benchmarks.train ...``
as a subprocess (one torch thread) and leaves ``result.json`` in the run's folder once that has exited with 0, so that
a rerun skips it.

By default the suite starts a local Ray with ``--jobs`` CPUs, on 127.0.0.1 only; ``address`` sends the same tasks to a
running Ray cluster (``ray start``), whose nodes write to one output folder on a shared disk.
"""

import json
import logging
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any

from tqdm import tqdm

from benchmarks.suite.registry import ROOT, Run
from benchmarks.suite.results import is_done, monitor_steps, zoo_folder


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _time_left(steps: int, total_steps: int, start: float) -> str:
    """The time the remaining steps take at this machine's rate so far."""
    elapsed = time.monotonic() - start
    if steps == 0:
        return "time left: after the first episodes"
    return f"about {_duration(elapsed * (total_steps - steps) / steps)} left"


# Ray runs a task again when its worker or its node is lost (not when its run fails), at most this many times
MAX_RETRIES = 2
# What every run's subprocess gets on top of its worker's environment: one thread for torch and the BLAS, no display
TRAIN_ENVIRON = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
LOG_TAIL = 15


def train_run(run: Run, output: Path) -> dict[str, Any]:
    """
    One run, as the body of a Ray task: ``run.command`` as a subprocess that logs to ``train.log`` in the run's folder,
    then ``result.json`` there once the subprocess has exited with 0 and left its evaluations. The command is built
    where the task runs, with that node's interpreter and checkout: the nodes of a cluster may keep the project
    anywhere, but must see ``output`` at the same path.

    :param run: the run
    :param output: the suite's output folder
    :return: the attempt's ``returncode``, ``wall_s``, ``node_id``, ``hostname`` and ``worker_pid`` (which
        ``result.json`` keeps too), and ``log_tail``: the last lines of its log when it failed (so that the driver
        needs no access to the folder to show them)
    """
    import ray

    folder = run.folder(output)
    # A folder without a marker is a killed, lost or outdated attempt: start afresh
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    node = {"node_id": ray.get_runtime_context().get_node_id(), "hostname": socket.gethostname(), "worker_pid": os.getpid()}
    command = run.command(output)
    environ = {**os.environ, **TRAIN_ENVIRON}
    start = time.monotonic()
    with (folder / "train.log").open("w") as log:
        process = subprocess.Popen(command, cwd=ROOT, env=environ, stdout=log, stderr=subprocess.STDOUT)
        try:
            returncode = process.wait()
        except BaseException:
            # ray.cancel raises KeyboardInterrupt in the task: the run stops with it
            process.terminate()
            process.wait()
            raise
    wall = time.monotonic() - start
    zoo = zoo_folder(run, output)
    if returncode == 0 and zoo is not None and (zoo / "evaluations.npz").is_file():
        result = {"run": asdict(run), "wall_s": wall, "command": command, **node}
        # Renamed into place, so that no reader on a shared disk sees half a marker
        partial = folder / "result.json.partial"
        partial.write_text(json.dumps(result, indent=2))
        partial.replace(folder / "result.json")
        return {"returncode": 0, "wall_s": wall, **node, "log_tail": []}
    tail = (folder / "train.log").read_text().splitlines()[-LOG_TAIL:]
    return {"returncode": returncode, "wall_s": wall, **node, "log_tail": tail}


@contextmanager
def ray_session(jobs: int, address: str | None = None) -> Iterator[float]:
    """
    Start a local Ray, or connect to a cluster, for the ``with`` block; yields the seconds that ``ray.init`` took.

    The local Ray listens on 127.0.0.1 only: ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, read when ray is imported, keeps
    Ray from swapping the loopback address for the machine's own, which on Linux it does even for
    ``--node-ip-address=127.0.0.1``; the price is a single node. Token authentication is on (``RAY_AUTH_MODE=token``
    unless set otherwise), with the token of ``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH`` or ``~/.ray/auth_token``,
    which a local Ray makes when missing. Neither sends usage stats, and the local Ray starts no dashboard.

    :param jobs: the CPUs of the local Ray, hence its runs at a time; unused with ``address``
    :param address: ``auto`` or ``HOST:PORT`` of a running cluster that this machine is a node of; None for a local Ray
    """
    environ = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": os.environ.get("RAY_AUTH_MODE", "token")}
    if address is None:
        environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    previous = {key: os.environ.get(key) for key in environ}
    os.environ.update(environ)
    import ray

    try:
        start = time.monotonic()
        if address is None:
            ray.init(num_cpus=jobs, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
        else:
            ray.init(address=address, logging_level=logging.WARNING, log_to_driver=False)
        seconds = time.monotonic() - start
        if address is None and (addresses := {node["NodeManagerAddress"] for node in ray.nodes()}) != {"127.0.0.1"}:
            raise RuntimeError(
                f"The local Ray is on {', '.join(sorted(addresses))}, not on 127.0.0.1 only: ray was imported before "
                "benchmarks.suite set RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0; import it later, or set that variable first"
            )
        yield seconds
    finally:
        ray.shutdown()
        for key, value in previous.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _outcome(ref: Any) -> dict[str, Any]:
    """The outcome of a finished task, as ``train_run`` returns it; that of a failed task names Ray's error as its code."""
    import ray

    try:
        return ray.get(ref)
    except ray.exceptions.RayError as error:
        # Its worker or node was lost more than MAX_RETRIES times, or the task raised
        return {"returncode": type(error).__name__, "log_tail": str(error).splitlines()[-LOG_TAIL:]}


def copy_finished(run: Run, output: Path, others: list[Path]) -> bool:
    """
    Copy into ``output`` the run of the same settings (``Run``, the config's hash included) that one of the ``others``
    output folders has finished: the suites share identical runs. Returns whether one was copied.
    """
    for other in others:
        if other.resolve() != output.resolve() and is_done(run, other):
            shutil.rmtree(run.folder(output), ignore_errors=True)
            shutil.copytree(run.folder(other), run.folder(output))
            return True
    return False


def execute(
    runs: list[Run],
    output: Path,
    jobs: int,
    progress_interval: float = 15.0,
    address: str | None = None,
    others: list[Path] | None = None,
) -> list[Run]:
    """
    Run the unfinished runs as Ray tasks, one CPU each, with a progress bar over the finished ones and a line for
    each run that finishes or fails. Returns the runs that failed; a rerun retries them.

    :param runs: the suite's runs; those with a ``result.json`` of the same settings are skipped
    :param output: the suite's output folder, on a disk that every node of a cluster shares
    :param jobs: runs at a time on the local Ray; a cluster runs as many as it has CPUs
    :param progress_interval: seconds between updates of the training steps that the bar shows
    :param address: ``auto`` or ``HOST:PORT`` of a Ray cluster; None starts a local Ray with ``jobs`` CPUs
    :param others: other suites' output folders, whose finished runs of the same settings are copied, not run again
    """
    todo = [run for run in runs if not is_done(run, output)]
    copied = [run for run in todo if copy_finished(run, output, others or [])]
    todo = [run for run in todo if run not in copied]
    print(f"{len(runs) - len(todo)}/{len(runs)} runs already done, {len(todo)} to run", flush=True)
    if copied:
        print(f"({len(copied)} of the done ones copied from other suites' identical runs)", flush=True)
    if not todo:
        return []
    for run in todo:
        # A folder without a marker is a killed or outdated run: its task starts it afresh, and the bar counts no old steps
        shutil.rmtree(run.folder(output), ignore_errors=True)
    failed: list[Run] = []
    with ray_session(jobs, address) as seconds:
        import ray

        nodes = [node for node in ray.nodes() if node["Alive"]]
        cpus = int(ray.cluster_resources().get("CPU", 0))
        where = "a local Ray on 127.0.0.1" if address is None else f"the Ray cluster at {address}"
        print(f"Ray: {where}, {cpus} CPUs on {len(nodes)} node(s); ray.init took {seconds:.1f} s", flush=True)
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(train_run)
        pending = {task.options(name=run.name).remote(run, output): run for run in todo}
        total_steps = sum(run.n_timesteps for run in todo)
        finished_steps = 0
        start = time.monotonic()
        try:
            with tqdm(total=len(todo), unit="run", desc="runs", dynamic_ncols=True) as bar:
                while pending:
                    ready, _ = ray.wait(list(pending), num_returns=1, timeout=progress_interval)
                    for ref in ready:
                        run = pending.pop(ref)
                        outcome = _outcome(ref)
                        finished_steps += run.n_timesteps
                        if outcome["returncode"] == 0:
                            node = f"{outcome['hostname']}, node {outcome['node_id'][:8]}"
                            tqdm.write(f"finished {run.name} in {_duration(outcome['wall_s'])} ({node})")
                        else:
                            failed.append(run)
                            code = outcome["returncode"]
                            header = f"FAILED   {run.name} ({f'exit code {code}' if isinstance(code, int) else code}):"
                            tqdm.write("\n    ".join([header, *outcome["log_tail"]]))
                        bar.update()
                    steps = finished_steps + sum(monitor_steps(run, output)[0] for run in pending.values())
                    left = _time_left(steps, total_steps, start)
                    bar.set_postfix_str(f"{steps}/{total_steps} steps, {left}, {len(failed)} failed")
        except BaseException:
            # Ctrl-C or a bug of the runner: cancel the tasks (which stops their runs); the next call redoes them
            for ref in pending:
                ray.cancel(ref)
            print("Stopped: the unfinished runs will be redone next time", flush=True)
            raise
    return failed
