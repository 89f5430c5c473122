"""The suite's command as ``make bench`` runs it: a run of one's own beside the committed one, and reports that rebuild."""

import json
import shutil
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

import benchmarks.suite.cli as cli
from benchmarks import suite
from benchmarks.suite.compare import comparison_rows, expected_seconds
from benchmarks.suite.results import Results

LAKE = "ContinuousFrozenLake-v0"
QUICK = Path(suite.RESULTS) / "quick"


def fake_results(key: str, final_success: list[float], n_timesteps: int = 1000, seconds: float = 2.0) -> Results:
    """Hand-made records of ``key`` on the lake, one per seed, ending at the given success rates."""
    runs = []
    for seed, success in enumerate(final_success):
        run = suite.plan(suite.SUITES["quick"], n_timesteps=n_timesteps, seeds=(seed,))[0]
        run = replace(run, key=key)
        record = {
            "timesteps": np.array([n_timesteps // 2, n_timesteps]),
            "success_rate": np.array([0.0, success]),
            "mean_return": np.zeros(2),
            "seconds_per_1000": np.array(seconds),
        }
        runs.append((run, record))
    return {(key, LAKE): runs}


def test_comparison_rows_within_and_outside_the_committed_interval():
    committed = {**fake_results("rfpg", [0.9, 0.95, 1.0]), **fake_results("ddpg", [0.0, 0.1, 0.05])}
    yours = {**fake_results("rfpg", [0.95, 0.95, 0.9]), **fake_results("ddpg", [0.9, 1.0, 0.95])}
    inside, outside = comparison_rows(yours, committed)
    assert inside.startswith("| RFPG | ContinuousFrozenLake-v0 | 3, 1000 | 95 ± 4 | 95 [90, 100] |")
    assert inside.endswith("| yes |")
    assert outside.endswith("| no, above |")
    # Another training length, or a row the committed report lacks, is not compared
    (longer,) = comparison_rows(fake_results("rfpg", [1.0], n_timesteps=2000), committed)
    assert longer.endswith("| not comparable: 2000 steps, the committed row 1000 |")
    (missing,) = comparison_rows(fake_results("ddpg_goal", [1.0]), committed)
    assert missing.endswith("| no committed row |")


def test_expected_seconds_from_the_committed_rates():
    committed = fake_results("rfpg", [1.0, 1.0], seconds=3.0)
    runs = suite.plan(suite.SUITES["quick"], n_timesteps=1000)
    # Three RFPG runs of 1000 steps at 3 s / 1000, two at a time; the DDPG runs have no committed record
    assert expected_seconds(runs, committed, jobs=2) == (4.5, 6)


def test_report_only_rebuilds_the_committed_tables(tmp_path):
    output = tmp_path / "quick"
    shutil.copytree(QUICK / "evaluations", output / "evaluations")
    cli.main(["--suite", "quick", "--report-only", "--output", str(output)])
    summary = (output / "summary.md").read_text()
    assert "9/9 runs finished, 9 of them read from their records" in summary

    # The tables up to the per-seed one, every bootstrap CI included, are rebuilt exactly as committed (the figures
    # that need the models, such as the value maps, are not: the records hold no model)
    def tables(text: str) -> list[str]:
        lines = text.splitlines()
        return lines[3 : lines.index("## Per seed")]

    assert tables(summary) == tables((QUICK / "summary.md").read_text())


def test_records_stand_for_runs_only_when_asked(tmp_path, monkeypatch):
    """Without --committed every run trains, though committed records of the same settings exist."""
    committed, local = tmp_path / "committed", tmp_path / "local"
    shutil.copytree(QUICK / "evaluations", committed / "quick" / "evaluations")
    monkeypatch.setattr(cli, "RESULTS", committed)
    monkeypatch.setattr(cli, "LOCAL_RESULTS", local)
    trained: list = []
    monkeypatch.setattr(cli, "execute", lambda todo, *args: trained.extend(todo) or [])
    monkeypatch.setattr(cli, "report", lambda *args: "")
    cli.main(["--suite", "quick"])
    assert len(trained) == 9 and (local / "quick").is_dir()
    trained.clear()
    cli.main(["--suite", "quick", "--committed"])
    assert trained == []


def test_bench_trains_afresh_and_leaves_the_committed_records(tmp_path, monkeypatch, capsys):
    committed, local = tmp_path / "committed", tmp_path / "local"
    monkeypatch.setattr(cli, "RESULTS", committed)
    monkeypatch.setattr(cli, "LOCAL_RESULTS", local)
    one_run = ["--suite", "smoke", "--algos", "ddpg", "--env-ids", LAKE, "--jobs", "1"]
    cli.main([*one_run, "--committed"])
    record = committed / "smoke" / "evaluations" / f"ddpg_{LAKE}_seed0.csv"
    before = record.read_bytes(), record.stat().st_mtime_ns
    shutil.rmtree(committed / "smoke" / "runs")  # as in a fresh clone: the logs are not committed
    capsys.readouterr()
    cli.main(one_run)
    out = capsys.readouterr().out
    assert "0/1 runs already done, 1 to run" in out
    mine = local / "smoke" / "evaluations" / f"ddpg_{LAKE}_seed0.csv"
    assert mine.stat().st_mtime_ns > before[1]
    assert (record.read_bytes(), record.stat().st_mtime_ns) == before
    comparison = (local / "smoke" / "comparison.md").read_text()
    assert "| DDPG (r = w) | ContinuousFrozenLake-v0 | 1, 400 |" in comparison


def test_time_left_at_the_rate_so_far():
    from benchmarks.suite.runner import _time_left

    assert _time_left(0, 100, start=0.0) == "time left: after the first episodes"
    # A quarter of the steps in the time since start: three times as long again
    start = time.monotonic() - 60
    assert _time_left(25, 100, start) == "about 0:03:00 left"


def test_committed_runs_copy_what_other_suites_finished(tmp_path, monkeypatch):
    # With --committed and --algos, a run of another algorithm that another committed suite finished is copied for the
    # report, though it is not selected
    committed = tmp_path / "committed"
    monkeypatch.setattr(cli, "RESULTS", committed)
    monkeypatch.setattr(cli, "SUITES", {"smoke": suite.SUITES["smoke"], "other": suite.SUITES["smoke"]})
    monkeypatch.setattr(cli, "execute", lambda *args: [])
    monkeypatch.setattr(cli, "report", lambda *args: "")
    monkeypatch.setattr(cli, "collect_records", lambda *args: {})  # the fake run has no logs to read
    ddpg = next(run for run in suite.plan(suite.SUITES["smoke"]) if run.key == "ddpg")
    finished = ddpg.folder(committed / "other")
    finished.mkdir(parents=True)
    (finished / "result.json").write_text(json.dumps({"run": asdict(ddpg)}))
    cli.main(["--suite", "smoke", "--committed", "--algos", "rfpg"])
    assert suite.is_done(ddpg, committed / "smoke")
