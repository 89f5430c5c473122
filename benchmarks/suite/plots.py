"""
The report's figures: learning curves, the training episodes that reached a target, the value maps of RFPG's G with
the prediction error of its P, the success per reward design and rliable's performance profiles. ``plot_figures``
draws those of a suite.
"""

import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image

from benchmarks.suite.registry import ALGORITHMS, LAKES, MAX_PLOT_COLUMNS, MAX_VALUE_MAPS, Run, Suite
from benchmarks.suite.results import (
    TRAINING_SUCCESS_BINS,
    Results,
    compared_env_ids,
    evaluation_curves,
    final_scores,
    finished_env_ids,
    is_done,
    reward_design_scores,
    zoo_folder,
)
from benchmarks.suite.statistics import performance_profiles_with_ci

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# Colours of a saved figure: a palette of this many keeps every line and band of the plots (a third of the file)
FIGURE_COLOURS = 256


def save_figure(figure: "Figure", path: Path, dpi: int) -> None:
    """Save ``figure`` as a PNG with a palette of ``FIGURE_COLOURS`` colours, undithered, and close it."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi)
    plt.close(figure)
    image = Image.open(buffer).convert("RGB")
    image.quantize(colors=FIGURE_COLOURS, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(path, optimize=True)


def plot_learning_curves(results: Results, path: Path, lakes: bool = True) -> None:
    """
    Success rate and average return against env steps: the mean over seeds and its 95 % t-interval.

    :param lakes: every env is a lake: label the axes with the fixed start and r = w
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    env_ids = finished_env_ids(results)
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
            timesteps, values = evaluation_curves([evaluation for _, evaluation in runs], metric)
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
    save_figure(figure, path, dpi=120)


def plot_training_success(results: Results, path: Path) -> bool:
    """
    The share of the training episodes that reached a target over each tenth of the run, mean over the seeds that
    logged it: how soon exploration finds the targets, and how often the training episodes get there later on.

    :return: whether any run logged it (nothing is drawn otherwise)
    """
    curves: dict[tuple[str, str], tuple[np.ndarray, np.ndarray]] = {}
    for (key, env_id), runs in results.items():
        logged = [record["training_success_curve"] for _, record in runs]
        logged = [curve for curve in logged if len(curve) == TRAINING_SUCCESS_BINS and not np.isnan(curve).all()]
        if logged:
            n_timesteps = runs[0][0].n_timesteps
            steps = n_timesteps * np.arange(1, TRAINING_SUCCESS_BINS + 1) / TRAINING_SUCCESS_BINS
            # A tenth in which no seed's episode ended stays NaN, a gap in the line
            share = np.ma.masked_invalid(np.stack(logged)).mean(axis=0).filled(np.nan)
            curves[key, env_id] = steps, 100 * share
    if not curves:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env_ids = list(dict.fromkeys(env_id for _, env_id in curves))
    n_cols = min(len(env_ids), MAX_PLOT_COLUMNS)
    n_rows = -(-len(env_ids) // n_cols)
    figure, axes = plt.subplots(n_rows, n_cols, figsize=(5.5 * n_cols, 3.5 * n_rows), squeeze=False)
    for axis in axes.ravel()[len(env_ids) :]:
        axis.set_axis_off()
    for (key, env_id), (steps, share) in curves.items():
        axis = axes.ravel()[env_ids.index(env_id)]
        axis.plot(steps, share, marker="o", label=ALGORITHMS[key].label)
        axis.set_title(env_id)
    for axis in axes.ravel()[: len(env_ids)]:
        axis.set_xlabel("env steps (end of each tenth of the run)")
        axis.set_ylabel("training episodes at a target (%)")
        axis.set_ylim(-2, 102)
        axis.grid(alpha=0.3)
        axis.legend(loc="best", fontsize=8)
    figure.suptitle("Training episodes at a target, mean over seeds", fontsize=10)
    figure.tight_layout()
    save_figure(figure, path, dpi=100)
    return True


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


def plot_value_maps(results: Results, output: Path, path: Path) -> bool:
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
    save_figure(figure, path, dpi=110)
    return True


def plot_value_maps_per_seed(results: Results, output: Path, path: Path) -> bool:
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
    save_figure(figure, path, dpi=90)
    return True


def plot_reward_designs(designs: dict[str, list[float]], rfpg: list[float] | None, path: Path) -> None:
    """
    The final success of each reward design: a bar for the mean over seeds and a dot per seed, with RFPG's mean (no
    reward at all) as a line.

    :param designs: label -> final success per seed (%)
    :param rfpg: RFPG's final success per seed (%), or None
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(1.4 * len(designs) + 2, 4))
    positions = np.arange(len(designs))
    axis.bar(positions, [np.mean(values) for values in designs.values()], color="tab:blue", alpha=0.5)
    for position, values in zip(positions, designs.values(), strict=True):
        axis.scatter(np.full(len(values), position), values, color="tab:blue", zorder=3, s=16)
    if rfpg:
        axis.axhline(np.mean(rfpg), color="tab:red", label=f"RFPG, no reward ({np.mean(rfpg):.0f} %)")
        axis.legend(loc="upper left")
    axis.set_xticks(positions, list(designs), rotation=30, ha="right", fontsize=8)
    axis.set_ylabel("final success from the fixed start (%)")
    axis.set_ylim(-5, 105)
    axis.set_title("Success per reward design (bar: mean, dots: seeds)")
    figure.tight_layout()
    save_figure(figure, path, dpi=100)


def plot_performance_profiles(
    profiles: dict[str, np.ndarray], cis: dict[str, np.ndarray], taus: np.ndarray, path: Path
) -> None:
    """rliable's performance profiles: the fraction of runs above each final success, per algorithm, with CIs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import plot_utils

    figure, axis = plt.subplots(figsize=(10, 4))
    plot_utils.plot_performance_profiles(
        profiles,
        taus,
        performance_profile_cis=cis,
        ax=axis,
        xticks=[0, 25, 50, 75, 100],
        xlabel=r"final success from the fixed start ($\tau$, %)",
        ylabel=r"fraction of runs with success $> \tau$",
    )
    axis.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8)
    axis.set_title("Performance profiles over every env and seed (95 % CIs)")
    figure.tight_layout()
    save_figure(figure, path, dpi=100)


def plot_figures(suite: Suite, results: Results, output: Path, lakes: bool) -> list[tuple[str, str]]:
    """
    Draw the report's figures of a suite into ``output``.

    The value maps need RFPG's trained models, which are in the zoo's logs: where a run's logs are not here, the figures
    drawn when they were (from the same runs, which their records stand for) are kept.

    :param lakes: every env of the suite is a lake: label the learning curves with the fixed start and r = w
    :return: the file name and the caption of each figure that the report shows, drawn now or kept
    """
    if not results:
        return []
    designs = reward_design_scores(suite, results)
    if designs is not None:
        success, rfpg = designs
        plot_reward_designs(success, rfpg or None, output / "reward_designs.png")
    plot_learning_curves(results, output / "learning_curves.png", lakes)
    figures = [("learning_curves.png", "learning curves")]
    if plot_training_success(results, output / "training_success.png"):
        figures.append(("training_success.png", "training episodes that reached a target"))
    rfpg_lake_runs = [run for (key, _), runs in results.items() if key == "rfpg" for run, _ in runs if run.gym_id in LAKES]
    maps_drawable = all(is_done(run, output) for run in rfpg_lake_runs)
    for name, plot, caption in (
        ("value_map.png", plot_value_maps, "RFPG value and prediction error"),
        ("value_maps_per_seed.png", plot_value_maps_per_seed, "RFPG value per seed"),
    ):
        drawn = plot(results, output, output / name) if maps_drawable else (output / name).is_file()
        if drawn:
            figures.append((name, caption))
    if (output / "reward_designs.png").is_file() and suite.reward_designs:
        figures.append(("reward_designs.png", "success per reward design"))
    scores = final_scores(results, compared_env_ids(results))
    if len(scores) > 1:
        taus = np.linspace(0, 100, 101)
        profiles, cis = performance_profiles_with_ci({ALGORITHMS[key].label: s for key, s in scores.items()}, taus)
        plot_performance_profiles(profiles, cis, taus, output / "performance_profile.png")
        figures.append(("performance_profile.png", "performance profiles"))
    return figures
