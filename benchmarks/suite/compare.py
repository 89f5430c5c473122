"""
A run of a suite on the user's machine beside the committed one: the time it is expected to take, and, row by row,
whether its final success falls within the committed 95 % confidence interval.
"""

import math
from pathlib import Path

import numpy as np

from benchmarks.suite.registry import ALGORITHMS, Run
from benchmarks.suite.results import Results, final_success
from benchmarks.suite.statistics import iqm_with_ci

COMPARISON_HEADER = [
    "| algo | env_id | committed: seeds, steps | committed success (%) | committed IQM [95 % CI] | yours: seeds, steps | "
    "your success (%) | your IQM | within the committed CI? |",
    "|---|---|---|---|---|---|---|---|---|",
]


def expected_seconds(runs: list[Run], committed: Results, jobs: int) -> tuple[float, int]:
    """
    The wall time that ``runs`` are expected to take ``jobs`` at a time, from the mean s / 1000 steps of the committed
    records of the same algorithm and env (measured on the machine that wrote them, beside the suite's other runs), and
    how many of the runs have no such record.
    """
    seconds, unknown = 0.0, 0
    for run in runs:
        rates = [float(record["seconds_per_1000"]) for _, record in committed.get((run.key, run.env_id), [])]
        rate = float(np.nanmean(rates)) if rates and not np.isnan(rates).all() else math.nan
        if math.isnan(rate):
            unknown += 1
        else:
            seconds += rate * run.n_timesteps / 1000
    return seconds / max(jobs, 1), unknown


def comparison_rows(yours: Results, committed: Results) -> list[str]:
    """
    One row per (algorithm, env) of ``yours``: the committed final success and its IQM's 95 % CI beside yours, and
    whether your IQM lies within that CI ("yes"), above or below it, or cannot be compared (no committed row, or a
    committed row of another training length).
    """
    rows = []
    for (key, env_id), runs in yours.items():
        success = np.array(final_success(runs))
        iqm, _, _ = iqm_with_ci(success[:, None])
        label, steps = ALGORITHMS[key].label, runs[0][0].n_timesteps
        mine = f"{len(runs)}, {steps} | {success.mean():.0f} ± {success.std():.0f} | {iqm:.0f}"
        reference = committed.get((key, env_id))
        if reference is None:
            rows.append(f"| {label} | {env_id} | none | | | {mine} | no committed row |")
            continue
        committed_success = np.array(final_success(reference))
        committed_iqm, low, high = iqm_with_ci(committed_success[:, None])
        committed_steps = reference[0][0].n_timesteps
        if committed_steps != steps:
            verdict = f"not comparable: {steps} steps, the committed row {committed_steps}"
        elif low <= iqm <= high:
            verdict = "yes"
        else:
            verdict = f"no, {'above' if iqm > high else 'below'}"
        rows.append(
            f"| {label} | {env_id} | {len(reference)}, {committed_steps} | "
            f"{committed_success.mean():.0f} ± {committed_success.std():.0f} | "
            f"{committed_iqm:.0f} [{low:.0f}, {high:.0f}] | {mine} | {verdict} |"
        )
    return rows


def comparison_markdown(suite_name: str, yours: Results, committed: Results, committed_folder: Path) -> str:
    """``comparison.md``: this run's rows beside those of the committed report, ``benchmarks/results/<suite>``."""
    rows = comparison_rows(yours, committed)
    n_within = sum(row.endswith("| yes |") for row in rows)
    lines = [
        f"# Your run of the suite `{suite_name}` beside the committed one",
        "",
        f"The committed rows are those of `{committed_folder}/summary.md`, read from its records; yours were trained on "
        "this machine. Success is the last evaluation's success rate (mean ± std over seeds); a row is within the "
        "committed CI where your IQM over seeds lies in the committed IQM's 95 % stratified bootstrap CI. With few "
        "seeds the CIs are wide, and a row outside one is a difference worth a look, not a proof of one.",
        "",
        *COMPARISON_HEADER,
        *rows,
        "",
        f"{n_within} of {len(rows)} rows within the committed CI.",
    ]
    return "\n".join(lines) + "\n"
