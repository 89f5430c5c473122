"""The suite's ``summary.md``: the summary, per-seed diagnosis and aggregate tables, and the figures."""

import os
import platform
from pathlib import Path

import numpy as np

from benchmarks.suite.plots import plot_figures
from benchmarks.suite.registry import ALGORITHMS, BOOTSTRAP_REPS, LAKES, SUCCESS_THRESHOLD, Run, Suite
from benchmarks.suite.results import (
    Results,
    collect_records,
    compared_env_ids,
    evaluation_curves,
    every_seed,
    final_scores,
    final_success,
    finished_env_ids,
    is_done,
    reward_design_scores,
    save_record,
    steps_to_success,
)
from benchmarks.suite.statistics import iqm_with_ci, probability_of_improvement_with_ci


def summary_rows(results: Results) -> list[str]:
    rows = []
    for (key, env_id), runs in results.items():
        evaluations = [evaluation for _, evaluation in runs]
        timesteps, success = evaluation_curves(evaluations, "success_rate")
        _, returns = evaluation_curves(evaluations, "mean_return")
        final_success, final_return = 100 * success[:, -1], returns[:, -1]
        iqm, low, high = iqm_with_ci(final_success[:, None])
        to_success = np.array([steps_to_success(timesteps, curve) for curve in success])
        n_reached = int(np.isfinite(to_success).sum())
        reached = (
            f"{np.nanmean(to_success):.0f} ({n_reached}/{len(runs)} seeds)" if n_reached else f"not reached (0/{len(runs)})"
        )
        seconds = np.nanmean([float(record["seconds_per_1000"]) for _, record in runs])
        rows.append(
            f"| {ALGORITHMS[key].label} | {env_id} | {runs[0][0].n_timesteps} | {len(runs)} | "
            f"{final_success.mean():.0f} ± {final_success.std():.0f} | {iqm:.0f} [{low:.0f}, {high:.0f}] | "
            f"{final_return.mean():.2f} ± {final_return.std():.2f} | {reached} | {seconds:.2f} |"
        )
    return rows


def diagnosis_rows(results: Results) -> list[str]:
    """
    Per run on a lake or where the Monitor logged the training episodes' success: the final success, where the last
    evaluation's episodes ended on a lake (the eval env's return r = w is +1 at the goal, -1 in a hole and 0 at the time
    limit), how often the training episodes reached the goal and the env step at which the first one did.
    """
    rows = []
    for (key, env_id), runs in results.items():
        for run, record in runs:
            overall, recent = record["training_success"]
            if run.gym_id not in LAKES and np.isnan(overall):
                continue
            goal, hole, timeout = record["last_outcomes"]
            outcomes = f"{goal:.0f} / {hole:.0f} / {timeout:.0f}" if run.gym_id in LAKES else "n/a"
            first = float(record["first_training_success"])
            # No step where no training episode reached the goal; a record written before the step was measured has none
            first_label = _step(first, "none" if overall == 0 else "n/a")
            to_success = steps_to_success(record["timesteps"], record["success_rate"])
            rows.append(
                f"| {ALGORITHMS[key].label} | {env_id} | {run.seed} | {100 * record['success_rate'][-1]:.0f} | "
                f"{outcomes} | {_percent(overall)} | {_percent(recent)} | {first_label} | "
                f"{_step(to_success, 'not reached')} |"
            )
    return rows


def _percent(share: float) -> str:
    return "n/a" if np.isnan(share) else f"{100 * share:.0f}"


def _step(step: float, missing: str) -> str:
    return f"{step:.0f}" if np.isfinite(step) else missing


def aggregate_rows(results: Results, env_ids: list[str]) -> list[str]:
    """IQM of the final success over every env and seed, per algorithm (envs with the same seeds only)."""
    rows = []
    for key, scores in final_scores(results, env_ids).items():
        iqm, low, high = iqm_with_ci(scores)
        rows.append(f"| {ALGORITHMS[key].label} | {scores.shape[1]} | {scores.shape[0]} | {iqm:.0f} [{low:.0f}, {high:.0f}] |")
    return rows


def reference_key(results: Results) -> str | None:
    """
    The RFPG that the others are compared with: RFPG with no tuning argument (``rfpg_defaults``) where it ran, else the
    suite's main RFPG config (``rfpg``), else its first RFPG config.
    """
    keys = list(dict.fromkeys(key for key, _ in results))
    preferred = [key for key in ("rfpg_defaults", "rfpg") if key in keys]
    return preferred[0] if preferred else next((key for key in keys if ALGORITHMS[key].algo == "rfpg"), None)


def improvement_rows(results: Results, env_ids: list[str]) -> list[str]:
    """
    P(RFPG > X) on the final success, over the envs that RFPG and X both finished on every seed (as many as any run of
    the results has), for every other algorithm X.
    """
    reference = reference_key(results)
    if reference is None:
        return []
    n_seeds = every_seed(results)

    def scores(key: str, tasks: list[str]) -> np.ndarray:
        # Stratified by task: (n_seeds, n_tasks), with as many seeds on every task
        return np.array([final_success(results[(key, env_id)]) for env_id in tasks]).T

    rows = []
    for key in dict.fromkeys(key for key, _ in results):
        tasks = [
            env_id for env_id in env_ids if all(len(results.get((name, env_id), [])) == n_seeds for name in (key, reference))
        ]
        if key == reference or not tasks:
            continue
        probability, low, high = probability_of_improvement_with_ci(scores(reference, tasks), scores(key, tasks))
        rows.append(f"| {ALGORITHMS[key].label} | {len(tasks)} | {probability:.2f} [{low:.2f}, {high:.2f}] |")
    return rows


def _introduction(
    suite_name: str,
    suite: Suite,
    runs: list[Run],
    results: Results,
    n_recorded: int,
    lakes: bool,
    jobs: int,
    command: str | None,
    address: str | None,
) -> list[str]:
    """What wrote the report and on what, how the runs train and are evaluated, and the summary table."""
    import gymnasium
    import rl_zoo3
    import stable_baselines3
    import torch as th

    example = runs[0]
    return [
        f"# Benchmark suite `{suite_name}`",
        "",
        f"Written by `{command or f'python -m benchmarks.suite --suite {suite_name}'}` "
        f"({sum(len(finished) for finished in results.values())}/{len(runs)} runs finished"
        f"{f', {n_recorded} of them read from their records in evaluations/' if n_recorded else ''}, "
        f"{f'{jobs} at a time' if address is None else f'on the Ray cluster at {address}'}, "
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
        *summary_rows(results),
    ]


def _aggregate_section(results: Results, lakes: bool) -> list[str]:
    env_ids = compared_env_ids(results)
    if len(env_ids) <= 1:
        return []
    left_out = [env_id for env_id in finished_env_ids(results) if env_id not in env_ids]
    note = (
        ["", f"Left out, finished on every seed by fewer algorithms: {', '.join(f'`{env_id}`' for env_id in left_out)}."]
        if left_out
        else []
    )
    return [
        "",
        f"## IQM of the final success over all {'lakes' if lakes else 'envs'} and seeds",
        "",
        "Over the envs that at least two algorithms finished on every seed, for each algorithm that finished all of them.",
        *note,
        "",
        "| algo | envs | seeds | IQM success (%) [95 % CI] |",
        "|---|---|---|---|",
        *aggregate_rows(results, env_ids),
    ]


def _improvement_section(results: Results, env_ids: list[str]) -> list[str]:
    improvement = improvement_rows(results, env_ids)
    reference = reference_key(results)
    if not improvement or reference is None:
        return []
    return [
        "",
        "## Probability of improvement",
        "",
        "P(RFPG > X): the probability that a run of RFPG ends with a higher success than a run of X on the same "
        "env (ties count half), averaged over the envs that both finished on every seed, with a 95 % stratified "
        "bootstrap CI (rliable's "
        f"`probability_of_improvement`, {BOOTSTRAP_REPS} resamples). 0.5 is level; above 0.5 RFPG is ahead."
        + ("" if reference == "rfpg" else f" RFPG here is {ALGORITHMS[reference].label}."),
        "",
        "| X | envs | P(RFPG > X) [95 % CI] |",
        "|---|---|---|",
        *improvement,
    ]


def _reward_design_section(suite: Suite, results: Results) -> list[str]:
    """Each reward design's final success, the best, the worst and the spread of their means, against RFPG's."""
    scores = reward_design_scores(suite, results)
    if scores is None:
        return []
    designs, rfpg = scores
    means = {label: float(np.mean(values)) for label, values in designs.items()}
    best, worst = max(means, key=means.__getitem__), min(means, key=means.__getitem__)
    return [
        "",
        "## Sensitivity to the reward design",
        "",
        "The final success of each reward design, per seed, and how far it moves with the design: a choice that "
        "RFPG, which reads no reward, never has to make.",
        "",
        "| design | success per seed (%) | mean (%) |",
        "|---|---|---|",
        *(f"| {label} | {', '.join(f'{v:.0f}' for v in runs)} | {means[label]:.0f} |" for label, runs in designs.items()),
        "",
        f"Best: {best} ({means[best]:.0f} %); worst: {worst} ({means[worst]:.0f} %); spread of the means: "
        f"{means[best] - means[worst]:.0f} points"
        + (f". RFPG, with no reward: {', '.join(f'{v:.0f}' for v in rfpg)} % ({np.mean(rfpg):.0f} %)." if rfpg else "."),
    ]


def _per_seed_section(results: Results, figures: set[str]) -> list[str]:
    diagnosis = diagnosis_rows(results)
    if not diagnosis:
        return []
    return [
        "",
        "## Per seed",
        "",
        "Where the last evaluation's episodes ended on a lake, the share of the training episodes (with exploration; "
        "on a lake from random starts) that reached the goal, over the whole run and over its last 100 episodes, and "
        "the env step at which the first of them reached it: 'none' where exploration never found a target ('n/a': not "
        "measured)."
        + (" `training_success.png` has the share over each tenth of the run." if "training_success.png" in figures else "")
        + (" The value map of every RFPG seed is `value_maps_per_seed.png`." if "value_maps_per_seed.png" in figures else ""),
        "",
        f"| algo | env_id | seed | success (%) | goal / hole / time limit (%) | training success (%) "
        f"| last 100 (%) | first target at | steps to {100 * SUCCESS_THRESHOLD:.0f} % |",
        "|---|---|---|---|---|---|---|---|---|",
        *diagnosis,
    ]


def summary_markdown(
    suite_name: str,
    suite: Suite,
    runs: list[Run],
    results: Results,
    figures: list[tuple[str, str]],
    *,
    lakes: bool,
    n_recorded: int,
    jobs: int,
    command: str | None = None,
    address: str | None = None,
) -> str:
    """
    The text of ``summary.md``.

    :param results: the records of the finished runs (``collect_records``)
    :param figures: the file name and caption of each figure to show (``plot_figures``)
    :param lakes: every env of the suite is a lake
    :param n_recorded: how many of the finished runs were read from their records, not from the zoo's logs
    :param jobs: the runs at a time of the local Ray
    :param command: the command line that wrote the report; None for the suite's default one
    :param address: the Ray cluster that ran the suite, in place of ``jobs``; None for a local Ray
    """
    env_ids = finished_env_ids(results)
    lines = [
        *_introduction(suite_name, suite, runs, results, n_recorded, lakes, jobs, command, address),
        *_aggregate_section(results, lakes),
        *_improvement_section(results, env_ids),
        *_reward_design_section(suite, results),
        *_per_seed_section(results, {name for name, _ in figures}),
    ]
    if figures:
        lines += ["", *(f"![{caption}]({name})" for name, caption in figures)]
    lines += [
        "",
        "Per run: its evaluations, `evaluations/<algo>_<env_id>_seed<seed>.csv`, and its settings and the measures of its "
        "logs, `evaluations/<algo>_<env_id>_seed<seed>.json` (the report is written from these where the zoo's logs, "
        "`runs/`, are not on the machine).",
    ]
    return "\n".join(lines) + "\n"


def report(
    suite_name: str,
    suite: Suite,
    runs: list[Run],
    output: Path,
    jobs: int,
    command: str | None = None,
    address: str | None = None,
) -> str:
    """
    Write the CSVs, the figures and ``summary.md`` from the finished runs; returns the summary.

    :param jobs: the runs at a time of the local Ray
    :param address: the Ray cluster that ran the suite, in place of ``jobs``; None for a local Ray
    """
    results = collect_records(runs, output)
    # The records read from the zoo's logs are saved, so that they stand for their runs where the logs are gone
    from_logs = [(run, record) for finished in results.values() for run, record in finished if is_done(run, output)]
    for run, record in from_logs:
        save_record(run, output, record)
    n_recorded = sum(len(finished) for finished in results.values()) - len(from_logs)
    lakes = all(run.gym_id in LAKES for run in runs)
    figures = plot_figures(suite, results, output, lakes)
    summary = summary_markdown(
        suite_name,
        suite,
        runs,
        results,
        figures,
        lakes=lakes,
        n_recorded=n_recorded,
        jobs=jobs,
        command=command,
        address=address,
    )
    (output / "summary.md").write_text(summary)
    return summary
