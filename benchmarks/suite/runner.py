"""How a suite runs: each run is a subprocess ``python -m benchmarks.train ...``, ``--jobs`` at a time, that leaves
``result.json`` when it finishes, so that a rerun skips it."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from benchmarks.suite.registry import ALGORITHMS, LAKE_MONITOR_KWARGS, LAKES, ROOT, TASKS, Algorithm, Suite
from benchmarks.zoo import HYPERPARAMS


def _zoo_kwargs(kwargs: dict[str, Any]) -> list[str]:
    """Env kwargs in the zoo's command-line syntax, ``key:python-expression``."""
    return [f"{key}:{value!r}" for key, value in kwargs.items()]


@dataclass(frozen=True)
class Run:
    key: str
    env_id: str
    seed: int
    n_timesteps: int
    eval_freq: int
    eval_episodes: int
    hyperparams: dict[str, str]
    config_hash: str

    @property
    def algorithm(self) -> Algorithm:
        return ALGORITHMS[self.key]

    @property
    def name(self) -> str:
        return f"{self.key} {self.env_id} seed {self.seed}"

    @property
    def gym_id(self) -> str:
        """The registered env id: ``env_id`` itself or the id of the task it names (its goal lake for HER entries)"""
        return self.algorithm.gym_id(self.env_id)

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The training env's kwargs: the config's, with the task's on top"""
        entry = yaml.safe_load((HYPERPARAMS / self.algorithm.conf).read_text())[self.gym_id]
        return {**entry.get("env_kwargs", {}), **(TASKS[self.env_id].env_kwargs if self.env_id in TASKS else {})}

    @property
    def eval_env_kwargs(self) -> dict[str, Any]:
        """The evaluation env's kwargs on a lake: the task's map, from the fixed start, with the sparse reward r = w"""
        return {**(TASKS[self.env_id].env_kwargs if self.env_id in TASKS else {}), "start": "fixed"}

    def folder(self, output: Path) -> Path:
        return output / "runs" / self.key / self.env_id / f"seed_{self.seed}"

    def command(self, output: Path) -> list[str]:
        command = [
            sys.executable,
            "-m",
            "benchmarks.train",
            "--algo",
            self.algorithm.algo,
            "--env",
            self.gym_id,
            "-conf",
            str(HYPERPARAMS / self.algorithm.conf),
            "--seed",
            str(self.seed),
            "-n",
            str(self.n_timesteps),
            "--eval-freq",
            str(self.eval_freq),
            "--eval-episodes",
            str(self.eval_episodes),
            "--num-threads",
            "1",
            "--device",
            "cpu",
            "-f",
            str(self.folder(output)),
        ]
        if self.env_id in TASKS:
            command += ["--env-kwargs", *_zoo_kwargs(self.env_kwargs)]
        if self.gym_id in LAKES:
            command += ["--eval-env-kwargs", *_zoo_kwargs(self.eval_env_kwargs)]
        params = dict(self.hyperparams)
        if self.gym_id in LAKES:
            params.setdefault("monitor_kwargs", LAKE_MONITOR_KWARGS)
        if params:
            command += ["-params", *(f"{key}:{value}" for key, value in params.items())]
        return command


def config_hash(algorithm: Algorithm, env_id: str) -> str:
    """A digest of the config entry (and the task) a run uses, so that editing either makes the run go again."""
    entry = yaml.safe_load((HYPERPARAMS / algorithm.conf).read_text())[algorithm.gym_id(env_id)]
    if env_id in TASKS:
        entry = {**entry, "task": asdict(TASKS[env_id])}
    return hashlib.sha256(json.dumps(entry, sort_keys=True).encode()).hexdigest()[:12]


def plan(suite: Suite, n_timesteps: int | None = None, seeds: tuple[int, ...] | None = None) -> list[Run]:
    runs = []
    for key in suite.algorithms:
        for env_id in suite.env_ids:
            steps = n_timesteps or suite.n_timesteps[env_id]
            for seed in seeds or suite.seeds:
                runs.append(
                    Run(
                        key,
                        env_id,
                        seed,
                        steps,
                        max(steps // suite.n_evaluations, 1),
                        suite.eval_episodes,
                        {**suite.hyperparams, **ALGORITHMS[key].params},
                        config_hash(ALGORITHMS[key], env_id),
                    )
                )
    return runs


def zoo_folder(run: Run, output: Path) -> Path | None:
    """The zoo's log folder of a run, ``<run folder>/<algo>/<env id>_<n>``, the latest one."""
    folders = sorted(
        (run.folder(output) / run.algorithm.algo).glob(f"{run.gym_id}_*"), key=lambda path: int(path.name.split("_")[-1])
    )
    return folders[-1] if folders else None


def is_done(run: Run, output: Path) -> bool:
    marker = run.folder(output) / "result.json"
    return marker.is_file() and json.loads(marker.read_text()).get("run") == asdict(run)


def monitor_steps(run: Run, output: Path) -> tuple[int, float, float]:
    """Env steps of the finished training episodes and the Monitor's clock: (steps, first t, last t) in seconds."""
    folder = zoo_folder(run, output)
    path = None if folder is None else folder / "0.monitor.csv"
    if path is None or not path.is_file():
        return 0, 0.0, 0.0
    rows = [line.split(",") for line in path.read_text().splitlines()[2:] if line.count(",") >= 2]
    try:
        lengths = [int(row[1]) for row in rows]
        times = [float(row[2]) for row in rows]
    except ValueError:  # a line being written
        return 0, 0.0, 0.0
    if not rows:
        return 0, 0.0, 0.0
    return sum(lengths), times[0], times[-1]


def training_seconds_per_1000(run: Run, output: Path) -> float:
    """Wall time per 1000 training steps, between the first and the last finished episode (evaluations included)."""
    folder = zoo_folder(run, output)
    if folder is None:
        return float("nan")
    rows = [line.split(",") for line in (folder / "0.monitor.csv").read_text().splitlines()[2:]]
    lengths = np.cumsum([int(row[1]) for row in rows])
    times = np.array([float(row[2]) for row in rows])
    if len(rows) < 2 or lengths[-1] == lengths[0]:
        return float("nan")
    return 1000 * (times[-1] - times[0]) / (lengths[-1] - lengths[0])


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def execute(runs: list[Run], output: Path, jobs: int, progress_interval: float = 15.0) -> list[Run]:
    """
    Run the unfinished runs, ``jobs`` at a time, and print progress. Returns the runs that failed.
    """
    todo = [run for run in runs if not is_done(run, output)]
    print(f"{len(runs) - len(todo)}/{len(runs)} runs already done, {len(todo)} to run, {jobs} at a time", flush=True)
    total_steps = sum(run.n_timesteps for run in todo)
    finished_steps = 0
    pending = list(todo)
    running: dict[subprocess.Popen, tuple[Run, float, Any]] = {}
    failed: list[Run] = []
    start = last_report = time.monotonic()
    environ = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    try:
        while pending or running:
            while pending and len(running) < jobs:
                run = pending.pop(0)
                folder = run.folder(output)
                # A folder without a marker is a killed or outdated run: start it afresh
                shutil.rmtree(folder, ignore_errors=True)
                folder.mkdir(parents=True)
                log = (folder / "train.log").open("w")
                process = subprocess.Popen(run.command(output), cwd=ROOT, env=environ, stdout=log, stderr=subprocess.STDOUT)
                running[process] = (run, time.monotonic(), log)
                print(f"started  {run.name} ({run.n_timesteps} steps), log: {folder / 'train.log'}", flush=True)
            time.sleep(0.5)
            for process in [process for process in running if process.poll() is not None]:
                run, started, log = running.pop(process)
                log.close()
                wall = time.monotonic() - started
                finished_steps += run.n_timesteps
                folder = zoo_folder(run, output)
                if process.returncode == 0 and folder is not None and (folder / "evaluations.npz").is_file():
                    result = {"run": asdict(run), "wall_s": wall, "command": run.command(output)}
                    (run.folder(output) / "result.json").write_text(json.dumps(result, indent=2))
                    print(f"finished {run.name} in {_duration(wall)}", flush=True)
                else:
                    failed.append(run)
                    tail = (run.folder(output) / "train.log").read_text().splitlines()[-15:]
                    print(f"FAILED   {run.name} (exit code {process.returncode}):", *tail, sep="\n    ", flush=True)
            now = time.monotonic()
            if running and now - last_report >= progress_interval:
                last_report = now
                partial = [(run, monitor_steps(run, output)[0]) for run, _, _ in running.values()]
                done_steps = finished_steps + sum(steps for _, steps in partial)
                elapsed = now - start
                eta = elapsed * (total_steps - done_steps) / done_steps if done_steps > 0 else float("nan")
                states = ", ".join(f"{run.name} {steps}/{run.n_timesteps}" for run, steps in partial)
                print(
                    f"[{_duration(elapsed)}] {len(todo) - len(pending) - len(running)}/{len(todo)} runs finished | {states} | "
                    f"{100 * done_steps / total_steps:.0f} % of the steps, about {_duration(eta) if eta == eta else '?'} left",
                    flush=True,
                )
    except BaseException:
        # Ctrl-C or a bug of the runner: stop the runs it started, which the next call redoes
        for process in running:
            process.terminate()
        for process in running:
            process.wait()
        print("Stopped: the unfinished runs will be redone next time", flush=True)
        raise
    return failed
