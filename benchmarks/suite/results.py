"""
Reading a run: whether it finished, the zoo's evaluations, its Monitor log and the success measures, and the run's
record; the records of a suite's runs, and the final success that the report compares.

A run's record is all that the report reads of it. It is written next to the report (``evaluations/<run>.csv``, the
evaluations, and ``evaluations/<run>.json``, the run's settings and the measures of its logs), so that the report can
be written again on a machine that no longer has the zoo's logs (``runs/`` is not committed): a record whose settings
are those of the planned run stands for it.
"""

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from benchmarks.suite.registry import ALGORITHMS, LAKES, SUCCESS_THRESHOLD, SURVIVAL_ENVS, Run, Suite

# The evaluation curves of a record, the columns of its CSV
CURVES = ("timesteps", "success_rate", "mean_return", "std_return", "mean_ep_length")
# The measures of its logs, in its JSON: the wall time per 1000 training steps, the share of the training episodes that
# reached the goal (over the run and its last 100 episodes, and over each of its TRAINING_SUCCESS_BINS parts), the env
# step at which the first of them reached it, and where the last evaluation's episodes ended (% goal, hole, time
# limit); NaN where they do not apply
MEASURES = ("seconds_per_1000", "training_success", "training_success_curve", "first_training_success", "last_outcomes")
TRAINING_SUCCESS_BINS = 10
SCALAR_MEASURES = ("seconds_per_1000", "first_training_success")
# The records of a suite's finished runs by (algorithm key, env id), in the order of the planned runs
Results = dict[tuple[str, str], list[tuple[Run, dict[str, np.ndarray]]]]


def zoo_folder(run: Run, output: Path) -> Path | None:
    """The zoo's log folder of a run, ``<run folder>/<algo>/<env id>_<n>``, the latest one."""
    folders = sorted(
        (run.folder(output) / run.algorithm.algo).glob(f"{run.gym_id}_*"), key=lambda path: int(path.name.split("_")[-1])
    )
    return folders[-1] if folders else None


def is_done(run: Run, output: Path) -> bool:
    """Whether the run has finished: its folder holds the ``result.json`` of ``runner.train_run``, of the same settings."""
    marker = run.folder(output) / "result.json"
    return marker.is_file() and json.loads(marker.read_text()).get("run") == asdict(run)


def monitor_steps(run: Run, output: Path) -> tuple[int, float, float]:
    """Env steps of the finished training episodes and the Monitor's clock: (steps, first t, last t) in seconds."""
    folder = zoo_folder(run, output)
    try:
        text = "" if folder is None else (folder / "0.monitor.csv").read_text()
    except OSError:  # not written yet, or removed by a retry of the run
        return 0, 0.0, 0.0
    rows = [line.split(",") for line in text.splitlines()[2:] if line.count(",") >= 2]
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
            # In float64 whatever the env logs (a bool, or Fetch's float32), so that equal counts give equal rates
            successes = (
                data["successes"].astype(np.float64).mean(axis=1) if "successes" in data else np.full(len(results), np.nan)
            )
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
    lines += [",".join(f"{value:.10g}" for value in row) for row in zip(*columns.values(), strict=True)]
    path.write_text("\n".join(lines) + "\n")


def evaluation_curves(evaluations: list[dict[str, np.ndarray]], key: str) -> tuple[np.ndarray, np.ndarray]:
    """Timesteps and values of ``key``, (n_seeds, n_evaluations), cut to the shortest run."""
    length = min(len(evaluation["timesteps"]) for evaluation in evaluations)
    return evaluations[0]["timesteps"][:length], np.stack([evaluation[key][:length] for evaluation in evaluations])


def steps_to_success(timesteps: np.ndarray, success: np.ndarray) -> float:
    """The first evaluation's timestep at which the success rate reached the threshold, NaN if none."""
    reached = np.flatnonzero(success >= SUCCESS_THRESHOLD)
    return float(timesteps[reached[0]]) if len(reached) else float("nan")


def training_episodes(run: Run, output: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """The length of each training episode and whether it reached the goal, from the Monitor (None if not logged)."""
    folder = zoo_folder(run, output)
    path = None if folder is None else folder / "0.monitor.csv"
    if path is None or not path.is_file():
        return None
    lines = path.read_text().splitlines()[1:]  # the first line is the Monitor's JSON header
    columns = lines[0].split(",")
    if "is_success" not in columns:
        return None
    length, success = columns.index("l"), columns.index("is_success")
    rows = [row.split(",") for row in lines[1:]]
    # A bool ("True") on the package's envs, a float ("1.0") on Gymnasium-Robotics' Fetch
    flags = [row[success] for row in rows]
    reached = [flag == "True" or (flag not in ("False", "") and float(flag) > 0) for flag in flags]
    return np.array([int(row[length]) for row in rows], dtype=int), np.array(reached, dtype=bool)


def training_success(run: Run, output: Path) -> tuple[float, float]:
    """Share of the training episodes that reached the goal, over the run and its last 100 episodes (NaN if not logged)."""
    episodes = training_episodes(run, output)
    if episodes is None or len(episodes[1]) == 0:
        return float("nan"), float("nan")
    successes = episodes[1].astype(float)
    return float(successes.mean()), float(successes[-100:].mean())


def training_success_curve(run: Run, output: Path) -> np.ndarray:
    """
    Share of the training episodes that reached the goal over each tenth of the run (``TRAINING_SUCCESS_BINS``): the
    episodes that ended in it. NaN where none ended there, or where it is not logged.
    """
    curve = np.full(TRAINING_SUCCESS_BINS, np.nan)
    episodes = training_episodes(run, output)
    if episodes is None:
        return curve
    lengths, successes = episodes
    ends = np.cumsum(lengths)
    bins = np.minimum((ends - 1) * TRAINING_SUCCESS_BINS // run.n_timesteps, TRAINING_SUCCESS_BINS - 1)
    for part in np.unique(bins):
        curve[part] = successes[bins == part].mean()
    return curve


def first_training_success(run: Run, output: Path) -> float:
    """
    The env step at which the first training episode that reached the goal ended: how long exploration took to find a
    target (NaN if none did, or if it is not logged).
    """
    episodes = training_episodes(run, output)
    if episodes is None or not episodes[1].any():
        return float("nan")
    lengths, successes = episodes
    return float(np.cumsum(lengths)[np.argmax(successes)])


def last_outcomes(run: Run, output: Path) -> tuple[float, float, float]:
    """
    Where the last evaluation's episodes ended on a lake (%): at the goal, in a hole, at the time limit; the eval env's
    return r = w is +1, -1 and 0. NaN off the lakes.
    """
    folder = zoo_folder(run, output)
    if run.gym_id not in LAKES or folder is None:
        return math.nan, math.nan, math.nan
    with np.load(folder / "evaluations.npz") as data:
        last = data["results"][-1]
    goal, hole, timeout = (100 * float(ended.mean()) for ended in (last > 0.5, last < -0.5, np.abs(last) <= 0.5))
    return goal, hole, timeout


def run_record(run: Run, output: Path) -> dict[str, np.ndarray]:
    """A finished run's record from the zoo's logs: its evaluation curves (``CURVES``) and ``MEASURES``."""
    return {
        **load_evaluations(run, output),
        "seconds_per_1000": np.array(training_seconds_per_1000(run, output)),
        "training_success": np.array(training_success(run, output)),
        "training_success_curve": training_success_curve(run, output),
        "first_training_success": np.array(first_training_success(run, output)),
        "last_outcomes": np.array(last_outcomes(run, output)),
    }


def record_files(run: Run, output: Path) -> tuple[Path, Path]:
    """The record's CSV and JSON: ``evaluations/<algo>_<env_id>_seed<seed>.csv`` and ``.json``."""
    # Not Path.with_suffix: a task's name can hold a dot (RandomLake8x8-map3-speed0.3)
    stem = output / "evaluations" / f"{run.key}_{run.env_id}_seed{run.seed}"
    return stem.parent / f"{stem.name}.csv", stem.parent / f"{stem.name}.json"


def save_record(run: Run, output: Path, record: dict[str, np.ndarray]) -> None:
    csv, json_path = record_files(run, output)
    write_csv(csv, {name: record[name] for name in CURVES})
    measures = {name: np.atleast_1d(record[name]).tolist() for name in MEASURES}
    # JSON has no NaN: a measure that does not apply is null
    measures = {name: [None if math.isnan(value) else value for value in values] for name, values in measures.items()}
    json_path.write_text(json.dumps({"run": asdict(run), **measures}, indent=1) + "\n")


def load_record(run: Run, output: Path) -> dict[str, np.ndarray] | None:
    """The committed record of a run with the same settings (``Run`` includes its config's digest), None if there is none."""
    csv, json_path = record_files(run, output)
    if not json_path.is_file() or not csv.is_file():
        return None
    saved = json.loads(json_path.read_text())
    if saved.get("run") != json.loads(json.dumps(asdict(run))):
        return None
    lines = csv.read_text().splitlines()
    columns = lines[0].split(",")
    if tuple(columns) != CURVES:
        return None
    values = np.array([[float(value) for value in line.split(",")] for line in lines[1:]]).reshape(-1, len(columns))
    record = {name: values[:, column] for column, name in enumerate(columns)}
    # A success rate counts episodes: a record written from a float32 mean carries its rounding, which would break ties
    record["success_rate"] = np.round(record["success_rate"] * run.eval_episodes) / run.eval_episodes
    for name in MEASURES:
        # A measure that the record does not hold was not logged for it: NaN
        measure = np.array([math.nan if value is None else value for value in saved.get(name, [None])], dtype=float)
        record[name] = measure.reshape(()) if name in SCALAR_MEASURES else measure
    return record


def copy_record(run: Run, output: Path, others: list[Path]) -> bool:
    """
    Copy into ``output`` the record of a run with the same settings from one of the ``others`` output folders (the
    suites share identical runs, also where only their records are left). Returns whether one was copied.
    """
    for other in others:
        if other.resolve() != output.resolve() and load_record(run, other) is not None:
            for source, target in zip(record_files(run, other), record_files(run, output), strict=True):
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(source.read_text())
            return True
    return False


def recorded(run: Run, output: Path, others: list[Path]) -> bool:
    """
    Whether only a record stands for the run, here or (copied) from the ``others``: no finished logs of it here or
    there, which are copied instead (``runner.copy_finished``).
    """
    if is_done(run, output) or any(other.resolve() != output.resolve() and is_done(run, other) for other in others):
        return False
    return load_record(run, output) is not None or copy_record(run, output, others)


def collect_records(runs: list[Run], output: Path) -> Results:
    """
    The record of every finished run: from the zoo's logs, or where its logs are not here, its committed record; a run
    with neither is left out. It writes nothing: saving the records read from the logs is the caller's.
    """
    results: Results = {}
    for run in runs:
        record = run_record(run, output) if is_done(run, output) else load_record(run, output)
        if record is not None:
            results.setdefault((run.key, run.env_id), []).append((run, record))
    return results


def finished_env_ids(results: Results) -> list[str]:
    return list(dict.fromkeys(env_id for _, env_id in results))


def every_seed(results: Results) -> int:
    """How many seeds a finished task has in full: the most runs of any algorithm on any env of the results."""
    return max((len(runs) for runs in results.values()), default=0)


def compared_env_ids(results: Results) -> list[str]:
    """
    The envs that the aggregates over envs cover: those that at least two algorithms finished on as many seeds as any
    run of the results has (every such env where the results hold only one algorithm), so that an env that is not yet
    finished does not drop every algorithm from them.
    """
    n_seeds = every_seed(results)
    complete = [env_id for (_, env_id), runs in results.items() if len(runs) == n_seeds]
    n_compared = min(2, len(dict.fromkeys(key for key, _ in results)))
    return [env_id for env_id in finished_env_ids(results) if complete.count(env_id) >= n_compared]


def final_success(runs: list[tuple[Run, dict[str, np.ndarray]]]) -> list[float]:
    """The last evaluation's success rate (%) of each run."""
    return [100 * record["success_rate"][-1] for _, record in runs]


def final_scores(results: Results, env_ids: list[str]) -> dict[str, np.ndarray]:
    """The final success (%) per algorithm that finished every env with the same seeds, (n_seeds, n_envs)."""
    scores = {}
    for key in dict.fromkeys(key for key, _ in results):
        per_env = [results.get((key, env_id)) for env_id in env_ids]
        if any(runs is None for runs in per_env) or len({len(runs) for runs in per_env if runs}) != 1:
            continue
        scores[key] = np.array([final_success(runs) for runs in per_env if runs]).T
    return scores


def reward_design_scores(suite: Suite, results: Results) -> tuple[dict[str, list[float]], list[float]] | None:
    """
    For a suite of reward designs on one env (``Suite.reward_designs``): the final success per seed (%) of each design,
    by label (every algorithm but RFPG), and of RFPG, which reads no reward. None for any other suite.
    """
    env_ids = finished_env_ids(results)
    designs = {ALGORITHMS[key].label: final_success(runs) for (key, _), runs in results.items() if key != "rfpg"}
    if not (suite.reward_designs and len(env_ids) == 1 and designs):
        return None
    return designs, final_success(results.get(("rfpg", env_ids[0]), []))
