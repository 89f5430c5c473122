"""Run a benchmark suite, algorithms x env ids x seeds, through the zoo entry point ``benchmarks.train``, and report it.

Each run is a subprocess ``python -m benchmarks.train ...`` (one torch thread), ``--jobs`` of them at a time. Every
run on a lake trains from random starts (the configs in ``benchmarks/hyperparams/``) and is evaluated by the zoo's
``EvalCallback`` from the fixed start with the sparse reward r = w. A finished run leaves ``result.json`` in its
folder: a rerun skips it, and redoes a run that was killed or whose settings changed. The runner writes, under
``benchmarks/results/<suite>/``: ``summary.md``, ``learning_curves.png``, ``value_map.png`` (when RFPG is in the suite),
``evaluations/*.csv`` (one per run) and ``runs/`` (the zoo's log folders)::

    python -m benchmarks.suite --suite quick --jobs 2
    python -m benchmarks.suite --suite paper --jobs 2        # about an hour on 2 cores
    python -m benchmarks.suite --suite rewards --jobs 2      # claim (2): DDPG under four reward designs
    python -m benchmarks.suite --suite buffers --jobs 2      # claim (3): small and large experience pools
    python -m benchmarks.suite --suite gym --jobs 2          # reward-free MountainCar and CartPole
    python -m benchmarks.suite --suite horizon --jobs 2      # both lakes: RFPG against the hand-shaped DDPG
    python -m benchmarks.suite --suite random_lakes --jobs 2 # 20 unseen generate_random_map lakes
    python -m benchmarks.suite --suite mountain_car --jobs 2 # RFPG's defaults on MountainCar
    python -m benchmarks.suite --suite quick --n-timesteps 2000 --output /tmp/quick   # a shorter try
    python -m benchmarks.suite --suite quick --report-only   # rewrite the report from the finished runs
"""

import argparse
import hashlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from benchmarks.zoo import HYPERPARAMS

ROOT = Path(__file__).parent.parent
RESULTS = Path(__file__).parent / "results"
LAKE4, LAKE8 = "ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"
SUCCESS_THRESHOLD = 0.9
# The widest row of learning-curve panels; the value maps show the first MAX_VALUE_MAPS lakes
MAX_PLOT_COLUMNS = 5
MAX_VALUE_MAPS = 4
BOOTSTRAP_REPS = 2000


MOUNTAIN_CAR, LUNAR_LANDER, CARTPOLE = (
    "RewardFreeMountainCarContinuous-v0",
    "RewardFreeLunarLanderContinuous-v3",
    "RewardFreeCartPoleContinuous-v1",
)
# The same lakes as goal-conditioned tasks (envs/goal_lake.py), for the baselines with HER
GOAL_LAKES = {LAKE4: "ContinuousFrozenLakeGoal-v0", LAKE8: "ContinuousFrozenLakeGoal8x8-v0"}
LAKES = (LAKE4, LAKE8, *GOAL_LAKES.values())
# Envs with failure states and no targets: an episode that lasts until the time limit is a success
SURVIVAL_ENVS = (CARTPOLE,)
# Evaluate the lakes from the fixed start with the sparse reward r = w (the env's defaults), whatever the training env
# The Monitor logs whether each training episode on a lake reached the goal (the per-seed diagnosis reads it)
LAKE_MONITOR_KWARGS = "dict(info_keywords=('is_success',))"


@dataclass(frozen=True)
class Task:
    """
    A task that is not a registered id of its own: a registered env id with env kwargs on top of its config's.

    :param env_id: the registered id, whose config entry (``benchmarks/hyperparams/*.yml``) the task uses
    :param env_kwargs: keyword arguments of ``gym.make``, for training and evaluation alike
    """

    env_id: str
    env_kwargs: dict[str, Any]


def random_lake(size: int, map_seed: int, speed: float) -> Task:
    """A ``generate_random_map`` lake (p = 0.8), in the 8x8 lake's config (200 steps per episode)."""
    return Task(LAKE8, {"map_name": None, "size": size, "map_seed": map_seed, "speed": speed})


# Lakes that are in no config and in no test: unseen maps of two sizes, at two speeds
RANDOM_LAKES = {
    f"RandomLake{size}x{size}-map{map_seed}-speed{speed}": random_lake(size, map_seed, speed)
    for size in (6, 8)
    for speed in (0.3, 0.2)
    for map_seed in range(5)
}
SMOKE_LAKE = "RandomLake4x4-map0-speed0.5"
TASKS: dict[str, Task] = {**RANDOM_LAKES, SMOKE_LAKE: random_lake(4, 0, 0.5)}


def _zoo_kwargs(kwargs: dict[str, Any]) -> list[str]:
    """Env kwargs in the zoo's command-line syntax, ``key:python-expression``."""
    return [f"{key}:{value!r}" for key, value in kwargs.items()]


@dataclass(frozen=True)
class Algorithm:
    """
    An entry of the benchmark: a zoo algorithm with one config file.

    :param params: ``-params`` overrides of this entry on top of its config (zoo syntax: Python expressions)
    :param goal_env: whether it trains on the goal-conditioned lake (``GOAL_LAKES``) of a suite's lake, for HER; its
        rows keep the lake's name, since the task and the evaluation (from the fixed start to G) are the same
    """

    label: str
    algo: str
    conf: str
    params: dict[str, str] = field(default_factory=dict)
    goal_env: bool = False

    def gym_id(self, env_id: str) -> str:
        """The registered id that this entry trains on for a suite's env id or task"""
        registered = TASKS[env_id].env_id if env_id in TASKS else env_id
        return GOAL_LAKES[registered] if self.goal_env else registered


ALGORITHMS = {
    "rfpg": Algorithm("RFPG", "rfpg", "rfpg.yml"),
    "ddpg": Algorithm("DDPG (r = w)", "ddpg", "ddpg.yml"),
    "ddpg_shaped": Algorithm("DDPG (shaped r, eq. 1)", "ddpg", "ddpg_shaped.yml"),
    # The reward a practitioner writes: r = 10 w - d / n per step
    "ddpg_goal": Algorithm("DDPG (hand-shaped r = 10 w - d/n)", "ddpg", "ddpg_goal.yml"),
    # Potential-based shaping with the geodesic distance to the goal (Ng et al., 1999): a design that keeps the optimum
    "ddpg_potential": Algorithm("DDPG (potential-based shaping)", "ddpg", "ddpg_potential.yml"),
    "td3": Algorithm("TD3 (r = w)", "td3", "td3.yml"),
    "sac": Algorithm("SAC (r = w)", "sac", "sac.yml"),
    # sb3-contrib's off-policy algorithms on the sparse reward
    "tqc": Algorithm("TQC (r = w)", "tqc", "tqc.yml"),
    "crossq": Algorithm("CrossQ (r = w)", "crossq", "crossq.yml"),
    # The standard tool for sparse goal-reaching: hindsight experience replay on the goal-conditioned lakes
    **{
        f"{key}_her": Algorithm(f"{label} + HER (r = w)", key, f"{key}_her.yml", goal_env=True)
        for key, label in (("sac", "SAC"), ("td3", "TD3"), ("ddpg", "DDPG"), ("tqc", "TQC"))
    },
    # Claim (2) of §3.2: more reward designs for DDPG, eq. 1 with weaker weights and another norm
    "ddpg_shaped_weak": Algorithm("DDPG (shaped r, eq. 1, b = 0.01/n)", "ddpg", "ddpg_shaped_weak.yml"),
    "ddpg_shaped_l1": Algorithm("DDPG (shaped r, eq. 1, b = 0.01/n, L1)", "ddpg", "ddpg_shaped_l1.yml"),
    # Claim (3) of §3.2: small experience pools (the configs' own buffer_size is 1e6, more than any run's steps)
    **{
        f"{key}_buffer_{size}": Algorithm(f"{label}, buffer {size}", key, f"{key}.yml", {"buffer_size": str(size)})
        for key, label in (("rfpg", "RFPG"), ("ddpg", "DDPG (r = w)"))
        for size in (1000, 5000)
    },
    # Gymnasium's own tasks, reward-free (envs/reward_free.py): the baselines train on the env's reward
    "ddpg_env": Algorithm("DDPG (env reward, normal noise 0.1)", "ddpg", "ddpg.yml"),
    "ddpg_ou": Algorithm("DDPG (env reward, OU noise 0.5, the zoo's)", "ddpg", "ddpg_ou.yml"),
    "rfpg_ou": Algorithm("RFPG (OU noise 0.5, gamma 0.99)", "rfpg", "rfpg_ou.yml"),
}


@dataclass(frozen=True)
class Suite:
    """
    :param algorithms: keys of ``ALGORITHMS``
    :param env_ids: registered env ids, or names of ``TASKS``
    :param seeds: one run per seed
    :param n_timesteps: training steps per env id
    :param n_evaluations: evaluations per run, every ``n_timesteps // n_evaluations`` steps
    :param eval_episodes: episodes per evaluation
    :param hyperparams: ``-params`` overrides on top of the configs (zoo syntax: Python expressions)
    """

    algorithms: tuple[str, ...]
    env_ids: tuple[str, ...]
    seeds: tuple[int, ...]
    n_timesteps: dict[str, int]
    n_evaluations: int
    eval_episodes: int
    hyperparams: dict[str, str] = field(default_factory=dict)


SUITES = {
    # A few minutes on 2 cores: RFPG takes about 7 ms per step, DDPG about 3 ms
    "quick": Suite(("rfpg", "ddpg", "ddpg_goal"), (LAKE4,), (0, 1, 2), {LAKE4: 10_000}, n_evaluations=10, eval_episodes=20),
    # Both lakes, paper protocol: RFPG against the baseline to beat, DDPG with a practitioner's hand-shaped reward
    "horizon": Suite(
        ("rfpg", "ddpg_goal"),
        (LAKE4, LAKE8),
        (0, 1, 2, 3, 4),
        {LAKE4: 20_000, LAKE8: 40_000},
        n_evaluations=20,
        eval_episodes=50,
    ),
    "paper": Suite(
        ("rfpg", "ddpg", "ddpg_shaped", "td3", "sac"),
        (LAKE4, LAKE8),
        (0, 1, 2, 3, 4),
        {LAKE4: 20_000, LAKE8: 40_000},
        n_evaluations=20,
        eval_episodes=50,
    ),
    # Claim (2) of §3.2: RFPG, which has no reward, against DDPG under four reward designs
    "rewards": Suite(
        ("rfpg", "ddpg", "ddpg_shaped", "ddpg_shaped_weak", "ddpg_shaped_l1"),
        (LAKE4,),
        (0, 1, 2),
        {LAKE4: 20_000},
        n_evaluations=10,
        eval_episodes=50,
    ),
    # Claim (3) of §3.2: experience pools of 1000 and 5000 transitions, and one that keeps every step
    "buffers": Suite(
        ("rfpg_buffer_1000", "rfpg_buffer_5000", "rfpg", "ddpg_buffer_1000", "ddpg_buffer_5000", "ddpg"),
        (LAKE4,),
        (0, 1, 2),
        {LAKE4: 20_000},
        n_evaluations=10,
        eval_episodes=50,
    ),
    # Reward-free on Gymnasium's own tasks: RFPG reads only w, the baselines the env's reward
    "gym": Suite(
        ("rfpg", "rfpg_ou", "ddpg_env", "ddpg_ou"),
        (MOUNTAIN_CAR, CARTPOLE),
        (0, 1, 2),
        {MOUNTAIN_CAR: 50_000, CARTPOLE: 20_000},
        n_evaluations=10,
        eval_episodes=10,
    ),
    # Unseen lakes: generate_random_map lakes of two sizes at two speeds, one training seed per map
    "random_lakes": Suite(
        ("rfpg", "ddpg_goal"),
        tuple(RANDOM_LAKES),
        (0,),
        {name: 20_000 if task.env_kwargs["size"] == 6 else 30_000 for name, task in RANDOM_LAKES.items()},
        n_evaluations=10,
        eval_episodes=50,
    ),
    # The baselines a user would really pick (issue 10), on the paper's protocol: a reward that keeps the optimum,
    # hindsight experience replay on the goal-conditioned lakes, and sb3-contrib's TQC and CrossQ on the sparse reward.
    # RFPG and the hand-shaped DDPG on the same protocol are the horizon suite's rows. This suite has not been run yet
    "baselines": Suite(
        ("ddpg_potential", "sac_her", "tqc_her", "ddpg_her", "td3_her", "tqc", "crossq"),
        (LAKE4, LAKE8),
        (0, 1, 2, 3, 4),
        {LAKE4: 20_000, LAKE8: 40_000},
        n_evaluations=20,
        eval_episodes=50,
    ),
    # MountainCar with RFPG's defaults (no per-env noise or gamma); the gym suite has the baselines
    "mountain_car": Suite(("rfpg",), (MOUNTAIN_CAR,), (0, 1, 2), {MOUNTAIN_CAR: 50_000}, n_evaluations=10, eval_episodes=10),
    "lunar": Suite(("rfpg", "ddpg_env"), (LUNAR_LANDER,), (0,), {LUNAR_LANDER: 100_000}, n_evaluations=10, eval_episodes=10),
    # For the tests: every code path in seconds, with learning switched on early
    "smoke": Suite(
        ("rfpg", "ddpg"),
        (LAKE4, SMOKE_LAKE),
        (0,),
        {LAKE4: 400, SMOKE_LAKE: 400},
        n_evaluations=2,
        eval_episodes=2,
        hyperparams={"learning_starts": "100"},
    ),
}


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


def load_evaluations(run: Run, output: Path) -> dict[str, np.ndarray]:
    """
    Per evaluation: timesteps, success rate, mean and std return (on the lakes the eval env's sparse reward r = w),
    mean length. The success of an env in ``SURVIVAL_ENVS`` is lasting until the time limit.
    """
    folder = zoo_folder(run, output)
    assert folder is not None
    with np.load(folder / "evaluations.npz") as data:
        results, lengths = data["results"], data["ep_lengths"]
        if run.gym_id in SURVIVAL_ENVS:
            import gymnasium as gym

            import sb3_rfpg_envs  # noqa: F401  (registers the env ids)

            successes = (lengths >= gym.spec(run.gym_id).max_episode_steps).mean(axis=1)
        else:
            successes = data["successes"].mean(axis=1) if "successes" in data else np.full(len(results), np.nan)
        return {
            "timesteps": data["timesteps"],
            "success_rate": successes,
            "mean_return": results.mean(axis=1),
            "std_return": results.std(axis=1),
            "mean_ep_length": lengths.mean(axis=1),
        }


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [",".join(columns)]
    lines += [",".join(f"{value:g}" for value in row) for row in zip(*columns.values(), strict=True)]
    path.write_text("\n".join(lines) + "\n")


def _curves(evaluations: list[dict[str, np.ndarray]], key: str) -> tuple[np.ndarray, np.ndarray]:
    """Timesteps and values of ``key``, (n_seeds, n_evaluations), cut to the shortest run."""
    length = min(len(evaluation["timesteps"]) for evaluation in evaluations)
    return evaluations[0]["timesteps"][:length], np.stack([evaluation[key][:length] for evaluation in evaluations])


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


def steps_to_success(timesteps: np.ndarray, success: np.ndarray) -> float:
    """The first evaluation's timestep at which the success rate reached the threshold, NaN if none."""
    reached = np.flatnonzero(success >= SUCCESS_THRESHOLD)
    return float(timesteps[reached[0]]) if len(reached) else float("nan")


def summary_rows(results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], output: Path) -> list[str]:
    rows = []
    for (key, env_id), runs in results.items():
        evaluations = [evaluation for _, evaluation in runs]
        timesteps, success = _curves(evaluations, "success_rate")
        _, returns = _curves(evaluations, "mean_return")
        final_success, final_return = 100 * success[:, -1], returns[:, -1]
        iqm, low, high = iqm_with_ci(final_success[:, None])
        to_success = np.array([steps_to_success(timesteps, curve) for curve in success])
        n_reached = int(np.isfinite(to_success).sum())
        reached = (
            f"{np.nanmean(to_success):.0f} ({n_reached}/{len(runs)} seeds)" if n_reached else f"not reached (0/{len(runs)})"
        )
        seconds = np.nanmean([training_seconds_per_1000(run, output) for run, _ in runs])
        rows.append(
            f"| {ALGORITHMS[key].label} | {env_id} | {runs[0][0].n_timesteps} | {len(runs)} | "
            f"{final_success.mean():.0f} ± {final_success.std():.0f} | {iqm:.0f} [{low:.0f}, {high:.0f}] | "
            f"{final_return.mean():.2f} ± {final_return.std():.2f} | {reached} | {seconds:.2f} |"
        )
    return rows


def training_success(run: Run, output: Path) -> tuple[float, float]:
    """Share of the training episodes that reached the goal, over the run and its last 100 episodes (NaN if not logged)."""
    folder = zoo_folder(run, output)
    path = None if folder is None else folder / "0.monitor.csv"
    if path is None or not path.is_file():
        return float("nan"), float("nan")
    lines = path.read_text().splitlines()[1:]  # the first line is the Monitor's JSON header
    columns = lines[0].split(",")
    if "is_success" not in columns:
        return float("nan"), float("nan")
    column = columns.index("is_success")
    successes = np.array([row.split(",")[column] == "True" for row in lines[1:]], dtype=float)
    return (float(successes.mean()), float(successes[-100:].mean())) if len(successes) else (float("nan"), float("nan"))


def diagnosis_rows(results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], output: Path) -> list[str]:
    """
    Per run on a lake: the final success, where the last evaluation's episodes ended (the eval env's return r = w
    is +1 at the goal, -1 in a hole and 0 at the time limit) and how often the training episodes reached the goal.
    """
    rows = []
    for (key, env_id), runs in results.items():
        for run, evaluation in runs:
            folder = zoo_folder(run, output)
            if run.gym_id not in LAKES or folder is None:
                continue
            with np.load(folder / "evaluations.npz") as data:
                last = data["results"][-1]
            goal, hole, timeout = (100 * float(ended.mean()) for ended in (last > 0.5, last < -0.5, np.abs(last) <= 0.5))
            overall, recent = training_success(run, output)
            to_success = steps_to_success(evaluation["timesteps"], evaluation["success_rate"])
            rows.append(
                f"| {ALGORITHMS[key].label} | {env_id} | {run.seed} | {100 * evaluation['success_rate'][-1]:.0f} | "
                f"{goal:.0f} / {hole:.0f} / {timeout:.0f} | {100 * overall:.0f} | {100 * recent:.0f} | "
                f"{f'{to_success:.0f}' if np.isfinite(to_success) else 'not reached'} |"
            )
    return rows


def aggregate_rows(results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], env_ids: list[str]) -> list[str]:
    """IQM of the final success over every env and seed, per algorithm (envs with the same seeds only)."""
    rows = []
    for key in dict.fromkeys(key for key, _ in results):
        per_env = [results.get((key, env_id)) for env_id in env_ids]
        if any(runs is None for runs in per_env) or len({len(runs) for runs in per_env if runs}) != 1:
            continue
        scores = np.array(
            [[100 * evaluation["success_rate"][-1] for _, evaluation in runs] for runs in per_env if runs]
        ).T  # (n_seeds, n_envs)
        iqm, low, high = iqm_with_ci(scores)
        rows.append(f"| {ALGORITHMS[key].label} | {scores.shape[1]} | {scores.shape[0]} | {iqm:.0f} [{low:.0f}, {high:.0f}] |")
    return rows


def plot_learning_curves(
    results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], path: Path, lakes: bool = True
) -> None:
    """
    Success rate and average return against env steps: the mean over seeds and its 95 % t-interval.

    :param lakes: every env is a lake: label the axes with the fixed start and r = w
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    env_ids = list(dict.fromkeys(env_id for _, env_id in results))
    # One column per env, at most MAX_PLOT_COLUMNS to a row of (success, return) panels
    n_cols = min(len(env_ids), MAX_PLOT_COLUMNS)
    n_blocks = -(-len(env_ids) // n_cols)
    figure, axes = plt.subplots(2 * n_blocks, n_cols, figsize=(5.5 * n_cols, 7 * n_blocks), squeeze=False)
    for axis in axes.ravel():
        axis.set_axis_off()  # the panels of an env are switched on below

    def panels(env_id: str):
        """The success and the return panel of an env."""
        block, column = divmod(env_ids.index(env_id), n_cols)
        return axes[2 * block, column], axes[2 * block + 1, column]

    for (key, env_id), runs in results.items():
        for axis, (metric, scale) in zip(panels(env_id), (("success_rate", 100.0), ("mean_return", 1.0)), strict=True):
            timesteps, values = _curves([evaluation for _, evaluation in runs], metric)
            values = scale * values
            mean = values.mean(axis=0)
            (line,) = axis.plot(timesteps, mean, label=ALGORITHMS[key].label)
            if len(values) > 1:
                half_width = stats.t.ppf(0.975, len(values) - 1) * values.std(axis=0, ddof=1) / np.sqrt(len(values))
                axis.fill_between(timesteps, mean - half_width, mean + half_width, alpha=0.2, color=line.get_color())
    for env_id in env_ids:
        success_axis, return_axis = panels(env_id)
        success_axis.set_axis_on()
        return_axis.set_axis_on()
        success_axis.set_title(env_id)
        success_axis.set_ylabel("success rate from the fixed start (%)" if lakes else "success rate (%)")
        success_axis.set_ylim(-2, 102)
        return_axis.set_ylabel("average return (r = w)" if lakes else "average return (the env's reward)")
        if lakes:
            return_axis.set_ylim(-1.05, 1.05)
        return_axis.set_xlabel("env steps")
        for axis in (success_axis, return_axis):
            axis.grid(alpha=0.3)
    axes[0, 0].legend(loc="best")
    figure.suptitle("Mean over seeds, 95 % band")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _draw_lake(axis, env) -> None:
    """Holes, start and goal of the map on top of a panel whose data coordinates are cells (x right, y down)."""
    from matplotlib.patches import Rectangle

    for (row, col), letter in np.ndenumerate(env.desc):
        if letter == b"H":
            axis.add_patch(Rectangle((col, row), 1, 1, facecolor="none", edgecolor="black", hatch="//", linewidth=1.2))
        elif letter == b"G":
            axis.add_patch(Rectangle((col, row), 1, 1, facecolor="none", edgecolor="limegreen", linewidth=2.5))
        if letter in (b"S", b"G"):
            axis.text(col + 0.5, row + 0.5, letter.decode(), ha="center", va="center", fontsize=14, weight="bold")
    axis.set_xticks(range(env.n + 1))
    axis.set_yticks(range(env.n + 1))
    axis.set_xlabel("x (cells)")
    axis.set_ylabel("y (cells)")


def value_and_prediction_error(model, env, resolution: int = 20, n_directions: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """
    G(s) = min over the heads and the prediction error, on a grid of ``resolution`` points per cell.

    The error of a position is the mean over ``n_directions`` full-speed actions of
    ``|P(s, a) - s'|`` (in cells), with s' the next position without slip.

    :return: two arrays of shape (n * resolution, n * resolution), indexed [y, x]
    """
    import torch as th

    centres = (np.arange(env.n * resolution) + 0.5) / resolution
    xs, ys = np.meshgrid(centres, centres)
    positions = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float32)  # (n_points, 2)
    angles = 2 * np.pi * np.arange(n_directions) / n_directions
    actions = np.stack([np.cos(angles), np.sin(angles)], axis=1).astype(np.float32)  # (n_directions, 2)
    repeated = np.repeat(positions, n_directions, axis=0)  # (n_points * n_directions, 2)
    tiled = np.tile(actions, (len(positions), 1))
    true_next = np.clip(repeated + tiled * env.speed, 0.0, float(env.n))
    with th.no_grad():
        values = model.value_net(th.as_tensor(positions)).min(dim=1).values.numpy()
        predicted = model.predictor(th.as_tensor(repeated), th.as_tensor(model.policy.scale_action(tiled))).numpy()
    errors = np.linalg.norm(predicted - true_next, axis=1).reshape(len(positions), n_directions).mean(axis=1)
    shape = (len(centres), len(centres))
    return values.reshape(shape), errors.reshape(shape)


def _load_rfpg_and_lake(run: Run, output: Path):
    """The trained RFPG model of a finished run and its lake (the training env's map, unwrapped)."""
    import gymnasium as gym

    from sb3_rfpg import RFPG

    folder = zoo_folder(run, output)
    assert folder is not None
    model = RFPG.load(folder / f"{run.gym_id}.zip", device="cpu")
    return model, gym.make(run.gym_id, **run.env_kwargs).unwrapped


def plot_value_maps(results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], output: Path, path: Path) -> bool:
    """RFPG's G over each lake and its prediction network's error, for the first seed. False without RFPG on a lake."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = [(env_id, runs[0][0]) for (key, env_id), runs in results.items() if key == "rfpg" and runs[0][0].gym_id in LAKES]
    maps = maps[:MAX_VALUE_MAPS]
    if not maps:
        return False
    figure, axes = plt.subplots(len(maps), 2, figsize=(11, 5 * len(maps)), squeeze=False)
    for row, (env_id, run) in enumerate(maps):
        model, env = _load_rfpg_and_lake(run, output)
        values, errors = value_and_prediction_error(model, env)
        extent = (0, env.n, env.n, 0)
        image = axes[row, 0].imshow(values, extent=extent, cmap="RdBu", vmin=-1, vmax=1, interpolation="nearest")
        figure.colorbar(image, ax=axes[row, 0], label="G(s), min over heads")
        axes[row, 0].set_title(f"{env_id}\nRFPG value G(s) (seed {run.seed}, {run.n_timesteps} steps)")
        image = axes[row, 1].imshow(errors, extent=extent, cmap="magma", vmin=0, interpolation="nearest")
        figure.colorbar(image, ax=axes[row, 1], label="|P(s, a) - s'| (cells)")
        axes[row, 1].set_title(f"{env_id}\nprediction error, mean over 8 full-speed actions")
        for axis in axes[row]:
            _draw_lake(axis, env)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return True


def plot_value_maps_per_seed(
    results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]], output: Path, path: Path
) -> bool:
    """G of every RFPG run on a lake, one panel per (lake, seed), titled with its final success. False if none."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        (env_id, run, evaluation)
        for (key, env_id), runs in results.items()
        if key == "rfpg"
        for run, evaluation in runs
        if run.gym_id in LAKES
    ]
    if not panels:
        return False
    n_cols = min(len(panels), 5)
    n_rows = -(-len(panels) // n_cols)
    figure, axes = plt.subplots(n_rows, n_cols, figsize=(3.6 * n_cols, 3.6 * n_rows), squeeze=False)
    for axis in axes.ravel()[len(panels) :]:
        axis.set_axis_off()
    for axis, (env_id, run, evaluation) in zip(axes.ravel(), panels, strict=False):
        model, env = _load_rfpg_and_lake(run, output)
        values, _ = value_and_prediction_error(model, env, resolution=10, n_directions=1)
        axis.imshow(values, extent=(0, env.n, env.n, 0), cmap="RdBu", vmin=-1, vmax=1, interpolation="nearest")
        _draw_lake(axis, env)
        axis.set_xlabel("")
        axis.set_ylabel("")
        axis.set_title(f"{env_id}\nseed {run.seed}: {100 * evaluation['success_rate'][-1]:.0f} %", fontsize=8)
    figure.suptitle("RFPG value G(s) per seed (blue +1, red -1), final success from the fixed start")
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return True


def report(suite_name: str, suite: Suite, runs: list[Run], output: Path, jobs: int, command: str | None = None) -> str:
    """Write the CSVs, the figures and ``summary.md`` from the finished runs; returns the summary."""
    import gymnasium
    import rl_zoo3
    import stable_baselines3
    import torch as th

    results: dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]] = {}
    for run in runs:
        if not is_done(run, output):
            continue
        evaluation = load_evaluations(run, output)
        write_csv(output / "evaluations" / f"{run.key}_{run.env_id}_seed{run.seed}.csv", evaluation)
        results.setdefault((run.key, run.env_id), []).append((run, evaluation))

    example = runs[0]
    lakes = all(run.gym_id in LAKES for run in runs)
    lines = [
        f"# Benchmark suite `{suite_name}`",
        "",
        f"Written by `{command or f'python -m benchmarks.suite --suite {suite_name}'}` "
        f"({sum(len(finished) for finished in results.values())}/{len(runs)} runs finished, {jobs} at a time, "
        f"one torch thread each, {os.cpu_count()} CPU cores, {platform.machine()}; "
        f"Stable-Baselines3 {stable_baselines3.__version__}, RL Zoo {rl_zoo3.__version__}, Gymnasium {gymnasium.__version__}, "
        f"torch {th.__version__}).",
        "",
        *(
            [
                "Every algorithm trains from random starts (`env_kwargs: {start: random}`, configs in "
                f"`benchmarks/hyperparams/`) and is evaluated every n_timesteps / {suite.n_evaluations} steps by the zoo's "
                f"`EvalCallback`: {example.eval_episodes} episodes of the deterministic policy from the fixed start, "
                "10 % slip, sparse reward r = w (also for the shaped DDPG).",
            ]
            if lakes
            else [
                "RFPG reads only the state quantity w of `StateQuantityWrapper` (`envs/reward_free.py`); the other "
                "algorithms train on the env's own reward (configs in `benchmarks/hyperparams/`). Each is evaluated every "
                f"n_timesteps / {suite.n_evaluations} steps by the zoo's `EvalCallback`: {example.eval_episodes} episodes "
                "of the deterministic policy; success is w = 1 at the end of an episode, or for an env without targets "
                "(CartPole) reaching the time limit.",
            ]
        ),
        "",
        "- **success**: the last evaluation's success rate, mean ± std over seeds; **IQM**: its interquartile mean over "
        f"seeds with a 95 % stratified bootstrap CI (rliable, {BOOTSTRAP_REPS} resamples).",
        "- **return**: the last evaluation's mean episode return "
        + ("with r = w (+1 goal, -1 hole, 0 time limit), mean ± std." if lakes else "with the env's own reward, mean ± std."),
        f"- **steps to {100 * SUCCESS_THRESHOLD:.0f} %**: the first evaluation with a success rate of at least "
        f"{100 * SUCCESS_THRESHOLD:.0f} %, mean over the seeds that reached it.",
        "- **s / 1000 steps**: training wall time per 1000 env steps from the Monitor log, evaluations included.",
        "",
        "| algo | env_id | n_timesteps | seeds | success (%) | IQM success (%) [95 % CI] "
        f"| return{' (r = w)' if lakes else ''} "
        f"| steps to {100 * SUCCESS_THRESHOLD:.0f} % | s / 1000 steps |",
        "|---|---|---|---|---|---|---|---|---|",
        *summary_rows(results, output),
    ]
    env_ids = list(dict.fromkeys(env_id for _, env_id in results))
    if len(env_ids) > 1:
        lines += [
            "",
            f"## IQM of the final success over all {'lakes' if lakes else 'envs'} and seeds",
            "",
            "| algo | envs | seeds | IQM success (%) [95 % CI] |",
            "|---|---|---|---|",
            *aggregate_rows(results, env_ids),
        ]
    diagnosis = diagnosis_rows(results, output)
    if diagnosis:
        lines += [
            "",
            "## Per seed",
            "",
            "Where the last evaluation's episodes ended, and the share of the training episodes (from random starts, "
            "with exploration) that reached the goal, over the whole run and over its last 100 episodes. "
            "The value map of every RFPG seed is `value_maps_per_seed.png`.",
            "",
            f"| algo | env_id | seed | success (%) | goal / hole / time limit (%) | training success (%) "
            f"| last 100 (%) | steps to {100 * SUCCESS_THRESHOLD:.0f} % |",
            "|---|---|---|---|---|---|---|---|",
            *diagnosis,
        ]
    if results:
        plot_learning_curves(results, output / "learning_curves.png", lakes)
        figures = ["![learning curves](learning_curves.png)"]
        if plot_value_maps(results, output, output / "value_map.png"):
            figures.append("![RFPG value and prediction error](value_map.png)")
        if plot_value_maps_per_seed(results, output, output / "value_maps_per_seed.png"):
            figures.append("![RFPG value per seed](value_maps_per_seed.png)")
        lines += ["", *figures]
    lines += ["", "Raw evaluations per run: `evaluations/<algo>_<env_id>_seed<seed>.csv`; the zoo's logs: `runs/`."]
    summary = "\n".join(lines) + "\n"
    (output / "summary.md").write_text(summary)
    return summary


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", choices=sorted(SUITES), default="quick")
    parser.add_argument("--jobs", type=int, default=os.cpu_count(), help="runs in parallel (default: the number of CPUs)")
    parser.add_argument("--output", type=Path, default=None, help="results folder (default: benchmarks/results/<suite>)")
    parser.add_argument("--n-timesteps", type=int, default=None, help="override the training steps of every run")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="override the suite's seeds")
    parser.add_argument("--progress-interval", type=float, default=15.0, help="seconds between progress lines")
    parser.add_argument("--report-only", action="store_true", help="only rewrite the report from the finished runs")
    args = parser.parse_args(argv)

    suite = SUITES[args.suite]
    output = (args.output or RESULTS / args.suite).resolve()
    output.mkdir(parents=True, exist_ok=True)
    runs = plan(suite, args.n_timesteps, tuple(args.seeds) if args.seeds else None)
    failed = [] if args.report_only else execute(runs, output, max(args.jobs or 1, 1), args.progress_interval)
    command = " ".join(["python -m benchmarks.suite", *(sys.argv[1:] if argv is None else argv)])
    print(report(args.suite, suite, runs, output, max(args.jobs or 1, 1), command))
    print(f"Written to {output}")
    if failed:
        sys.exit(f"{len(failed)} runs failed: {', '.join(run.name for run in failed)}; rerun to retry them")


if __name__ == "__main__":
    main()
