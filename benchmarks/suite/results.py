"""Reading a finished run: the zoo's evaluations, its Monitor log and the success measures."""

from pathlib import Path

import numpy as np

from benchmarks.suite.registry import SUCCESS_THRESHOLD, SURVIVAL_ENVS
from benchmarks.suite.runner import Run, zoo_folder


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


def evaluation_curves(evaluations: list[dict[str, np.ndarray]], key: str) -> tuple[np.ndarray, np.ndarray]:
    """Timesteps and values of ``key``, (n_seeds, n_evaluations), cut to the shortest run."""
    length = min(len(evaluation["timesteps"]) for evaluation in evaluations)
    return evaluations[0]["timesteps"][:length], np.stack([evaluation[key][:length] for evaluation in evaluations])


def steps_to_success(timesteps: np.ndarray, success: np.ndarray) -> float:
    """The first evaluation's timestep at which the success rate reached the threshold, NaN if none."""
    reached = np.flatnonzero(success >= SUCCESS_THRESHOLD)
    return float(timesteps[reached[0]]) if len(reached) else float("nan")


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
