"""The benchmark suite: its runs, records, reports and statistics, and the studies beside it."""

import json
import shutil
from dataclasses import asdict, replace

import gymnasium as gym
import matplotlib
import numpy as np
import pytest
import torch as th
import yaml

from benchmarks import speed, suite
from benchmarks.goal_envs import IsSuccessInfoWrapper
from benchmarks.studies import deployed_target, planner, stalls
from benchmarks.suite.plots import plot_training_success
from benchmarks.suite.results import MEASURES
from sb3_rfpg import RFPG, GoalStateQuantityWrapper

matplotlib.use("Agg")

LAKE = "ContinuousFrozenLake-v0"


def test_baselines_suite_is_its_pieces():
    # Each piece is a working session's run; the union's report has every row, on one protocol, against RFPG
    union = suite.SUITES["baselines"]
    pieces = [suite.SUITES[name] for name in suite.BASELINE_PIECES]
    assert set(union.algorithms) == {key for piece in pieces for key in piece.algorithms}
    assert len(union.algorithms) == len(set(union.algorithms))
    runs = suite.plan(union)
    assert sorted(runs, key=str) == sorted({str(run): run for piece in pieces for run in suite.plan(piece)}.values(), key=str)
    # A piece's runs are the union's (so its records stand for them), RFPG's in every piece
    for piece in pieces:
        assert piece.algorithms[0] == "rfpg"
        assert replace(piece, algorithms=union.algorithms) == union
    # The hand-shaped rows are the horizon suite's runs, shared
    assert all(run in runs for run in suite.plan(suite.SUITES["horizon"]))


def test_suite_commands_evaluate_from_the_fixed_start(tmp_path):
    runs = suite.plan(suite.SUITES["paper"])
    assert len(runs) == 5 * 2 * 5
    assert {run.n_timesteps for run in runs if run.env_id == LAKE} == {20_000}
    for run in runs:
        command = run.command(tmp_path)
        assert command[command.index("--eval-env-kwargs") + 1] == "start:'fixed'"
        config = suite.ALGORITHMS[run.key].config
        assert command[command.index("-conf") + 1].endswith(config.partition("_")[0] + ".yml")
        assert (command[command.index("--variant") + 1] if "--variant" in command else "") == config.partition("_")[2]
    quick = suite.plan(suite.SUITES["quick"], n_timesteps=2000)
    assert {(run.n_timesteps, run.eval_freq) for run in quick} == {(2000, 200)}


def test_random_goal_maps_are_unseen_goal_lakes(tmp_path):
    # Each task is the 8x8 goal lake with random goals on a map of its own, trained and evaluated on that map
    import sb3_rfpg_envs  # noqa: F401  (registers the environments)
    from benchmarks.suite.registry import RANDOM_GOAL_MAPS, TASKS

    maps = set()
    for name, task in RANDOM_GOAL_MAPS.items():
        assert TASKS[name] == task
        env = gym.make(task.env_id, **task.env_kwargs).unwrapped
        assert env.goal == "random" and env.desc.shape == (8, 8)
        maps.add(env.desc.tobytes())
    assert len(maps) == len(RANDOM_GOAL_MAPS)
    run = next(run for run in suite.plan(suite.SUITES["random_goal_maps"]) if run.env_id == "RandomGoalLake8x8-map3")
    command = run.command(tmp_path)
    training, evaluation = command.index("--env-kwargs"), command.index("--eval-env-kwargs")
    assert "map_seed:3" in command[training:evaluation] and "start:'random'" in command[training:evaluation]
    assert "map_seed:3" in command[evaluation:] and "start:'fixed'" in command[evaluation:]


def test_suite_resume_marker(tmp_path):
    run = suite.plan(suite.SUITES["smoke"])[0]
    assert not suite.is_done(run, tmp_path)
    run.folder(tmp_path).mkdir(parents=True)
    (run.folder(tmp_path) / "result.json").write_text(json.dumps({"run": asdict(run)}))
    assert suite.is_done(run, tmp_path)
    # Changed settings redo the run
    assert not suite.is_done(replace(run, n_timesteps=run.n_timesteps + 1), tmp_path)
    assert not suite.is_done(replace(run, config_hash="0" * 12), tmp_path)


def test_suite_rerun_trains_the_selected_runs_again(tmp_path, monkeypatch):
    import benchmarks.suite.cli as cli

    trained = []
    monkeypatch.setattr(cli, "execute", lambda todo, *args: trained.extend(todo) or [])
    monkeypatch.setattr(cli, "report", lambda *args: "")
    runs = suite.plan(suite.SUITES["smoke"])
    for run in runs:
        run.folder(tmp_path).mkdir(parents=True)
        (run.folder(tmp_path) / "result.json").write_text(json.dumps({"run": asdict(run)}))
    # A finished run is skipped by the runner; --rerun removes the selected ones, so that the runner trains them again
    cli.main(["--suite", "smoke", "--output", str(tmp_path), "--algos", "rfpg", "--rerun"])
    rerun = [run for run in runs if run.key == "rfpg"]
    assert trained == rerun and len(rerun) == 2
    assert all(not suite.is_done(run, tmp_path) for run in rerun)
    assert all(suite.is_done(run, tmp_path) for run in runs if run.key != "rfpg")
    with pytest.raises(SystemExit):
        cli.main(["--suite", "smoke", "--output", str(tmp_path), "--rerun", "--report-only"])


def test_suite_rerun_never_copies_the_selected_runs_from_other_suites(tmp_path, monkeypatch):
    import benchmarks.suite.cli as cli

    trained, copied = [], []

    def copy_finished(run, output, others):
        # As if another committed suite had finished the identical run: copied into this suite's folder
        copied.append(run)
        run.folder(output).mkdir(parents=True, exist_ok=True)
        (run.folder(output) / "result.json").write_text(json.dumps({"run": asdict(run)}))
        return True

    monkeypatch.setattr(cli, "execute", lambda todo, *args: trained.extend(todo) or [])
    monkeypatch.setattr(cli, "report", lambda *args: "")
    monkeypatch.setattr(cli, "recorded", lambda *args: False)
    monkeypatch.setattr(cli, "copy_finished", copy_finished)
    runs = suite.plan(suite.SUITES["smoke"])
    cli.main(["--suite", "smoke", "--committed", "--output", str(tmp_path), "--algos", "rfpg", "--rerun"])
    # The other suites' runs stand for the runs left out, not for those that --rerun trains again with today's code
    rerun = [run for run in runs if run.key == "rfpg"]
    assert trained == rerun
    assert copied == [run for run in runs if run.key != "rfpg"]
    assert all(not suite.is_done(run, tmp_path) for run in rerun)


def test_value_and_prediction_error():
    env = gym.make("ContinuousFrozenLake8x8-v0").unwrapped
    model = RFPG("MlpPolicy", env, policy_kwargs={"net_arch": [16]})
    values, errors = suite.value_and_prediction_error(model, env, resolution=3)
    assert values.shape == errors.shape == (24, 24)
    assert np.all(np.isfinite(values)) and np.all(errors >= 0)


def test_steps_to_success():
    timesteps = np.array([100, 200, 300])
    assert suite.steps_to_success(timesteps, np.array([0.2, 0.9, 1.0])) == 200
    assert np.isnan(suite.steps_to_success(timesteps, np.array([0.2, 0.5, 0.8])))


def test_speed(tmp_path):
    output = tmp_path / "speed.md"
    arguments = ["--rounds", "1", "--env-steps", "10", "--gradient-steps", "10", "--decisions", "5", "--warmup", "300"]
    rows = ["RFPG", "RFPG (relabelled goals)", "DDPG", "SAC + HER"]
    speed.main([*arguments, "--algos", *rows, "--output", str(output)])
    table = output.read_text()
    # The header gives the command that wrote the table, its rows and output file included
    assert "--algos 'RFPG' 'RFPG (relabelled goals)' 'DDPG' 'SAC + HER'" in table.splitlines()[2]
    assert f"--output {output}`" in table.splitlines()[2]
    for name in rows:
        assert f"| {name} |" in table
    assert "| TD3 |" not in table
    # Every row times its decisions; the one that plans, also the build of its waypoint graph
    assert "| ms per decision |" in table and table.count("| RFPG (relabelled goals) |") == 2


def test_speed_on_a_goal_task_of_its_own(tmp_path):
    # On FetchReach every row trains on the task itself; RFPG reads w from GoalStateQuantityWrapper, SAC the reward
    pytest.importorskip("gymnasium_robotics")
    rfpg = speed.make_model("RFPG (relabelled goals)", suite.FETCH_REACH, 100, 0)
    sac = speed.make_model("SAC + HER", suite.FETCH_REACH, 100, 0)
    assert rfpg.env.env_is_wrapped(GoalStateQuantityWrapper) == [True]
    assert sac.env.env_is_wrapped(GoalStateQuantityWrapper) == [False]
    output = tmp_path / "speed.md"
    arguments = ["--rounds", "1", "--env-steps", "10", "--gradient-steps", "5", "--decisions", "2", "--warmup", "100"]
    speed.main(["--env", suite.FETCH_REACH, *arguments, "--algos", "RFPG (relabelled goals)", "--output", str(output)])
    header = output.read_text().splitlines()[2]
    assert f"--env {suite.FETCH_REACH} --algos" in header and f"thread, {suite.FETCH_REACH}, " in header


@pytest.mark.slow
def test_speed_of_every_row(tmp_path):
    output = tmp_path / "speed.md"
    speed.main(["--rounds", "1", "--env-steps", "10", "--gradient-steps", "10", "--warmup", "300", "--output", str(output)])
    table = output.read_text()
    for name in speed.ALGOS:
        assert f"| {name} |" in table


def test_suite_algos_must_be_in_the_suite(tmp_path, capsys):
    with pytest.raises(SystemExit):
        suite.main(["--suite", "smoke", "--algos", "crossq", "--output", str(tmp_path)])
    assert "suite 'smoke' has no algorithm crossq; it has rfpg, ddpg" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        suite.main(["--suite", "smoke", "--env-ids", suite.FETCH_REACH, "--output", str(tmp_path)])
    assert f"suite 'smoke' has no env id {suite.FETCH_REACH}; it has {LAKE}, {suite.SMOKE_LAKE}" in capsys.readouterr().err
    assert not (tmp_path / "summary.md").exists()


@pytest.mark.slow
def test_suite_smoke(tmp_path, capsys):
    suite.main(["--suite", "smoke", "--jobs", "2", "--output", str(tmp_path), "--progress-interval", "2"])
    summary = (tmp_path / "summary.md").read_text()
    assert "| RFPG | ContinuousFrozenLake-v0 | 400 | 1 |" in summary
    assert "| DDPG (r = w) | ContinuousFrozenLake-v0 | 400 | 1 |" in summary
    # A task: a random lake, trained and evaluated on its own map
    assert f"| RFPG | {suite.SMOKE_LAKE} | 400 | 1 |" in summary
    assert "## Per seed" in summary and f"| RFPG | {suite.SMOKE_LAKE} | 0 |" in summary
    figures = (
        "learning_curves.png",
        "training_success.png",
        "value_map.png",
        "value_maps_per_seed.png",
        "performance_profile.png",
    )
    for name in (*figures, f"evaluations/rfpg_{LAKE}_seed0.csv"):
        assert (tmp_path / name).stat().st_size > 0
    header = (tmp_path / "evaluations" / f"ddpg_{LAKE}_seed0.csv").read_text().splitlines()[0]
    assert header == "timesteps,success_rate,mean_return,std_return,mean_ep_length"
    # A second call finds the runs done and only writes the report again
    capsys.readouterr()
    suite.main(["--suite", "smoke", "--jobs", "2", "--output", str(tmp_path)])
    assert "4/4 runs already done, 0 to run" in capsys.readouterr().out
    # Without the zoo's logs (runs/ is not committed) the report is written again from the runs' records, the same
    smoke = suite.SUITES["smoke"]
    from_logs = suite.report("smoke", smoke, suite.plan(smoke), tmp_path, jobs=2)
    shutil.rmtree(tmp_path / "runs")
    from_records = suite.report("smoke", smoke, suite.plan(smoke), tmp_path, jobs=2)
    assert "4/4 runs finished, 4 of them read from their records in evaluations/" in from_records
    assert from_records.splitlines()[3:] == from_logs.splitlines()[3:] and "value_map.png" in from_records
    # A task's name can hold a dot: its record keeps the whole name
    assert (tmp_path / "evaluations" / f"rfpg_{suite.SMOKE_LAKE}_seed0.json").is_file() and "." in suite.SMOKE_LAKE
    # Another suite's output folder takes an identical run from these records, so it does not run it again
    run, other = suite.plan(smoke)[0], tmp_path / "other_suite"
    assert suite.load_record(run, other) is None and suite.recorded(run, other, [tmp_path])
    copied, original = suite.load_record(run, other), suite.load_record(run, tmp_path)
    np.testing.assert_array_equal(copied["success_rate"], original["success_rate"])
    # A record stands only for a run with the same settings
    assert "0/4 runs finished" in suite.report("smoke", smoke, suite.plan(smoke, n_timesteps=300), tmp_path, jobs=2)
    # P(RFPG > DDPG) over both envs, and the reward-design section of a suite of designs on one env
    assert "| DDPG (r = w) | 2 | " in summary and "## Probability of improvement" in summary
    designs = replace(suite.SUITES["smoke"], env_ids=(LAKE,), reward_designs=True)
    summary = suite.report("designs", designs, suite.plan(designs), tmp_path, jobs=2)
    assert "## Sensitivity to the reward design" in summary and "| DDPG (r = w) | " in summary
    assert (tmp_path / "reward_designs.png").stat().st_size > 0


def test_survival_success_is_reaching_the_time_limit(tmp_path):
    # CartPole has no targets: the suite counts an evaluation episode that lasts 500 steps as a success
    run = next(run for run in suite.plan(suite.SUITES["gym"]) if run.env_id == suite.CARTPOLE)
    folder = run.folder(tmp_path) / run.algorithm.algo / f"{run.env_id}_1"
    folder.mkdir(parents=True)
    np.savez(
        folder / "evaluations.npz",
        timesteps=np.array([1000, 2000]),
        results=np.array([[500.0, 20.0], [500.0, 500.0]]),
        ep_lengths=np.array([[500, 20], [500, 500]]),
        successes=np.zeros((2, 2)),
    )
    np.testing.assert_array_equal(suite.load_evaluations(run, tmp_path)["success_rate"], [0.5, 1.0])


def test_equal_success_counts_tie_whatever_the_env_logs(tmp_path):
    # 2 of 30 episodes: RFPG's wrapper logs a bool, Fetch a float32; both are the same rate, from the logs and from the
    # records, so that the probability of improvement counts them as a tie (0.5), not as a win
    from benchmarks.suite.statistics import probability_of_improvement_with_ci

    runs = [run for run in suite.plan(suite.SUITES["goals_fetch_push"]) if run.key in ("rfpg_goals", "sac_her_goals")]
    rates = []
    for run, dtype in zip(runs, (bool, np.float32), strict=True):
        folder = run.folder(tmp_path) / run.algorithm.algo / f"{run.env_id}_1"
        folder.mkdir(parents=True)
        successes = np.zeros((1, run.eval_episodes), dtype=dtype)
        successes[0, :2] = 1
        np.savez(
            folder / "evaluations.npz",
            timesteps=np.array([run.n_timesteps]),
            results=np.zeros((1, run.eval_episodes)),
            ep_lengths=np.full((1, run.eval_episodes), 50),
            successes=successes,
        )
        rates.append(suite.load_evaluations(run, tmp_path)["success_rate"])
    assert rates[0] == rates[1] == 2 / 30
    assert probability_of_improvement_with_ci(100 * rates[0].reshape(1, 1), 100 * rates[1].reshape(1, 1))[0] == 0.5
    # A record written from the float32 mean reads back as the count's rate
    run = runs[1]
    record = {**suite.load_evaluations(run, tmp_path), **{name: np.array([np.nan]) for name in MEASURES}}
    record["success_rate"] = record["success_rate"].astype(np.float32).astype(np.float64)
    assert record["success_rate"][0] != 2 / 30
    suite.save_record(run, tmp_path, record)
    loaded = suite.load_record(run, tmp_path)
    assert loaded is not None and loaded["success_rate"][0] == 2 / 30


def test_per_seed_diagnosis(tmp_path):
    # Where the evaluation episodes ended (r = w: +1 goal, -1 hole, 0 time limit) and the training episodes' success
    run = next(run for run in suite.plan(suite.SUITES["paper"]) if run.key == "rfpg" and run.env_id == LAKE)
    folder = run.folder(tmp_path) / run.algorithm.algo / f"{run.env_id}_1"
    folder.mkdir(parents=True)
    np.savez(
        folder / "evaluations.npz",
        timesteps=np.array([1000, 2000]),
        results=np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, -1.0, 0.0]]),
        ep_lengths=np.array([[100] * 4, [20, 20, 5, 100]]),
        successes=np.array([[0.0] * 4, [1.0, 1.0, 0.0, 0.0]]),
    )
    monitor = ['#{"t_start": 0.0, "env_id": "ContinuousFrozenLake-v0"}', "r,l,t,is_success"]
    monitor += [f"{int(success)},10,{i}.0,{success}" for i, success in enumerate([False] * 150 + [True] * 50)]
    (folder / "0.monitor.csv").write_text("\n".join(monitor) + "\n")
    assert suite.training_success(run, tmp_path) == (0.25, 0.5)
    # The first success ends the 151st episode of 10 steps
    assert suite.first_training_success(run, tmp_path) == 1510
    # Fetch logs its success as a float
    fetch_monitor = [line.replace("True", "1.0").replace("False", "0.0") for line in monitor]
    (folder / "0.monitor.csv").write_text("\n".join(fetch_monitor) + "\n")
    assert suite.training_success(run, tmp_path) == (0.25, 0.5)
    (folder / "0.monitor.csv").write_text("\n".join(monitor) + "\n")
    (row,) = suite.diagnosis_rows({(run.key, run.env_id): [(run, suite.run_record(run, tmp_path))]})
    assert row == f"| RFPG | {LAKE} | {run.seed} | 50 | 50 / 25 / 25 | 25 | 50 | 1510 | not reached |"


def test_training_success_over_the_run(tmp_path):
    # 20,000 steps in tenths of 2,000: 200 episodes of 10 steps in the first, none in the second, then one of 500 steps
    # that ends on step 2,500 and reached the goal; the curve is kept in the record and drawn
    run = next(run for run in suite.plan(suite.SUITES["paper"]) if run.key == "rfpg" and run.env_id == LAKE)
    assert run.n_timesteps == 20_000
    folder = run.folder(tmp_path) / run.algorithm.algo / f"{run.env_id}_1"
    folder.mkdir(parents=True)
    flags = [False] * 150 + [True] * 50
    monitor = ['#{"t_start": 0.0, "env_id": "ContinuousFrozenLake-v0"}', "r,l,t,is_success"]
    monitor += [f"{int(success)},10,{i}.0,{success}" for i, success in enumerate(flags)]
    monitor += ["1,500,200.0,True"]
    (folder / "0.monitor.csv").write_text("\n".join(monitor) + "\n")
    curve = suite.training_success_curve(run, tmp_path)
    np.testing.assert_array_equal(curve[:2], [0.25, 1.0])
    assert np.isnan(curve[2:]).all()
    np.savez(
        folder / "evaluations.npz",
        timesteps=np.array([10_000, 20_000]),
        results=np.zeros((2, 2)),
        ep_lengths=np.full((2, 2), 100),
        successes=np.zeros((2, 2)),
    )
    suite.save_record(run, tmp_path, suite.run_record(run, tmp_path))
    record = suite.load_record(run, tmp_path)
    assert record is not None
    np.testing.assert_array_equal(record["training_success_curve"], curve)
    assert plot_training_success({(run.key, run.env_id): [(run, record)]}, tmp_path / "training_success.png")
    assert (tmp_path / "training_success.png").stat().st_size > 0
    # A record written before the curve was measured has none: nothing to draw
    record["training_success_curve"] = np.array([np.nan])
    assert not plot_training_success({(run.key, run.env_id): [(run, record)]}, tmp_path / "none.png")


def test_per_seed_diagnosis_off_the_lakes(tmp_path):
    # A reward-free task whose training episodes never reached a target: the row says so; one not logged has no row
    runs = [run for run in suite.plan(suite.SUITES["lunar"]) if run.seed == 0]
    assert all("monitor_kwargs:dict(info_keywords=('is_success',))" in run.command(tmp_path) for run in runs)
    results = {}
    for run, logged in zip(runs[:2], (True, False), strict=True):
        folder = run.folder(tmp_path) / run.algorithm.algo / f"{run.gym_id}_1"
        folder.mkdir(parents=True)
        np.savez(
            folder / "evaluations.npz",
            timesteps=np.array([1000]),
            results=np.array([[-100.0, -120.0]]),
            ep_lengths=np.array([[200, 300]]),
            successes=np.zeros((1, 2)),
        )
        monitor = ['#{"t_start": 0.0, "env_id": "lander"}', "r,l,t,is_success" if logged else "r,l,t"]
        monitor += [f"-100,200,{i}.0" + (",False" if logged else "") for i in range(5)]
        (folder / "0.monitor.csv").write_text("\n".join(monitor) + "\n")
        results[(run.key, run.env_id)] = [(run, suite.run_record(run, tmp_path))]
    (row,) = suite.diagnosis_rows(results)
    assert row == f"| RFPG | {runs[0].env_id} | 0 | 0 | n/a | 0 | 0 | none | not reached |"


def test_aggregates_cover_the_envs_that_two_algorithms_finished():
    # An env that one algorithm alone has finished (RFPG on C), or that is not finished on every seed (D), is left out
    # of the aggregate, instead of dropping SAC
    from benchmarks.suite.report import aggregate_rows, improvement_rows
    from benchmarks.suite.results import compared_env_ids

    def runs(*success):
        return [(None, {"success_rate": np.array([0.0, rate])}) for rate in success]

    results = {
        ("rfpg_goals", "A"): runs(1.0, 0.9),
        ("sac_her_goals", "A"): runs(0.5, 0.7),
        ("rfpg_goals", "B"): runs(1.0, 1.0),
        ("sac_her_goals", "B"): runs(0.8, 0.6),
        ("rfpg_goals", "C"): runs(0.5, 0.5),
        # Two algorithms on one seed of D so far
        ("rfpg_goals", "D"): runs(0.5),
        ("sac_her_goals", "D"): runs(0.5),
    }
    assert compared_env_ids(results) == ["A", "B"]
    rows = aggregate_rows(results, compared_env_ids(results))
    assert [row.split(" | ")[:3] for row in rows] == [["| RFPG (relabelled goals)", "2", "2"], ["| SAC + HER", "2", "2"]]
    # The goal suite's RFPG is the one the others are compared with
    (row,) = improvement_rows(results, compared_env_ids(results))
    assert row.startswith("| SAC + HER | 2 | 1.00")
    # With one algorithm, every env it finished
    assert compared_env_ids({key: value for key, value in results.items() if key[0] == "rfpg_goals"}) == ["A", "B", "C"]


def test_planner_path_goes_around_the_holes():
    desc = np.array([list("SFF"), list("HHF"), list("GFF")])
    # No diagonal step past a hole's corner: the only way is round the right-hand side
    assert planner.shortest_path(desc) == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)]
    with pytest.raises(ValueError, match="cannot be reached"):
        planner.shortest_path(np.array([list("SH"), list("HG")]))
    outcomes = planner.planner_outcomes(LAKE, {}, episodes=10)
    assert outcomes["goal"] >= 0.9 and sum(outcomes.values()) == pytest.approx(1.0)


def test_probability_of_improvement(monkeypatch):
    from benchmarks.suite import statistics
    from benchmarks.suite.statistics import probability_of_improvement_with_ci

    monkeypatch.setattr(statistics, "BOOTSTRAP_REPS", 200)  # the intervals' logic, not their precision

    better, worse = np.array([[100.0, 90.0], [98.0, 96.0]]), np.array([[50.0, 0.0], [60.0, 80.0], [0.0, 10.0]])
    assert probability_of_improvement_with_ci(better, worse)[0] == 1.0
    assert probability_of_improvement_with_ci(worse, better)[0] == 0.0
    point, low, high = probability_of_improvement_with_ci(better, better)
    assert point == 0.5 and low <= 0.5 <= high


def test_bootstrap_intervals_are_the_same_on_every_call():
    from benchmarks.suite.statistics import iqm_with_ci

    scores = np.random.default_rng(3).uniform(0, 100, size=(5, 3))
    np.random.seed(1)
    expected = np.random.rand()
    np.random.seed(1)
    first = iqm_with_ci(scores)
    # The user's global NumPy generator is where it was: the bootstrap seeds its own draws and gives it back
    assert np.random.rand() == expected
    assert iqm_with_ci(scores) == first and first[1] < first[0] < first[2]


def test_performance_profiles():
    from benchmarks.suite.statistics import performance_profiles_with_ci

    # Runs (seeds) x tasks: the fraction of all six scores above each threshold
    scores = {"a": np.array([[100.0, 90.0, 0.0], [98.0, 96.0, 50.0]]), "b": np.zeros((2, 3))}
    taus = np.array([0.0, 49.0, 95.0, 100.0])
    profiles, cis = performance_profiles_with_ci(scores, taus)
    np.testing.assert_allclose(profiles["a"], [5 / 6, 5 / 6, 3 / 6, 0.0])
    np.testing.assert_allclose(profiles["b"], 0.0)
    assert cis["a"].shape == (2, 4) and np.all(cis["a"][0] <= profiles["a"]) and np.all(profiles["a"] <= cis["a"][1])


def test_suites_share_identical_runs(tmp_path):
    from benchmarks.suite.results import is_done
    from benchmarks.suite.runner import copy_finished

    run, other_run = suite.plan(suite.SUITES["smoke"])[:2]
    mine, theirs = tmp_path / "mine", tmp_path / "theirs"
    folder = run.folder(theirs)
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({"run": asdict(run)}))
    (folder / "log.txt").write_text("the zoo's log")
    # A run of other settings is not copied; the same run is, with everything in its folder
    assert not copy_finished(other_run, mine, [theirs])
    assert not copy_finished(replace(run, n_timesteps=run.n_timesteps + 1), mine, [theirs])
    assert copy_finished(run, mine, [mine, theirs])
    assert is_done(run, mine) and (run.folder(mine) / "log.txt").read_text() == "the zoo's log"


def test_is_success_info_wrapper():
    # The first step from the lake's start reaches no special state: w = 0, no success
    env = IsSuccessInfoWrapper(gym.make(LAKE), key="state_quantity")
    env.reset(seed=0)
    assert env.step(np.zeros(2, dtype=np.float32))[4]["is_success"] is False
    env = IsSuccessInfoWrapper(gym.make(LAKE))
    env.reset(seed=0)
    with pytest.raises(KeyError, match="no 'success' key"):
        env.step(np.zeros(2, dtype=np.float32))


class _FailsAfterThreeSteps(gym.Env):
    """Every episode ends in a failure (w = -1) at its third step, or is cut by the time limit there (``cut``)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def __init__(self, cut: bool = False):
        self.cut = cut

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.steps = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.steps += 1
        end = self.steps == 3
        w = -1.0 if end and not self.cut else 0.0
        obs = np.full(1, 0.1 * self.steps, dtype=np.float32)
        return obs, 0.0, end and not self.cut, end and self.cut, {"state_quantity": w}


def test_action_spread():
    # With G = 0 everywhere no action moves it, and its error at step t is gamma^(3 - t): median gamma^2
    from benchmarks.studies.action_spread import action_spread

    model = RFPG("MlpPolicy", _FailsAfterThreeSteps(), policy_kwargs=dict(net_arch=[8]), seed=0)
    for parameter in model.policy.value_net.parameters():
        parameter.data.zero_()
    measured = action_spread(model, _FailsAfterThreeSteps(), episodes=2)
    assert measured == pytest.approx({"episodes": 2, "states": 6, "spread": 0.0, "error": model.gamma**2, "below": 1.0})
    # Episodes cut by the time limit have no outcome to measure G's error against
    with pytest.raises(ValueError, match="no episode ended in a target or a failure"):
        action_spread(model, _FailsAfterThreeSteps(cut=True), episodes=2)


def test_model_error_pieces():
    # The transitions are whole episodes, and the flight is where no leg touches and the lander is above 0.25
    from benchmarks.studies.model_error import collect, in_flight, train_predictor

    observations, actions, next_observations = collect(50, 0.3, 0, np.random.default_rng(0))
    assert len(observations) == len(actions) == len(next_observations) >= 50
    th.testing.assert_close(observations[1:20], next_observations[:19])
    assert in_flight(observations, next_observations)[:10].all()
    touching = observations.clone()
    touching[0, 6] = 1.0
    assert not in_flight(touching, next_observations)[0]
    predictor = train_predictor(True, (observations, actions, next_observations), n_steps=2, batch_size=8)
    assert predictor.delta_scale is not None and not th.equal(predictor.delta_scale, th.ones(8))


def test_delta_scales_are_the_spread_of_p_s_own_targets():
    # The lake's two positions change alike; the goal lake's desired goal does not change at all
    from benchmarks.studies.delta_scales import STILL, change_scales

    lake = change_scales("ContinuousFrozenLake-v0", {"start": "random"}, None, steps=300, seed=0)
    assert lake.shape == (2,) and (lake > STILL).all() and lake.max() / lake.min() < 2
    goal_lake = change_scales("ContinuousFrozenLakeGoal-v0", {"start": "random"}, None, steps=300, seed=0)
    assert goal_lake.shape == (6,) and (goal_lake[:4] > STILL).all() and (goal_lake[4:] <= STILL).all()


def model_deploys_target(folder) -> bool:
    return bool(RFPG.load(folder / "model.zip").policy.predict_with_target)


def test_the_deployed_target_study_evaluates_both_actors_on_a_zoo_run(tmp_path, capsys):
    # A run's folder as the zoo writes it: the final model, and its settings beside it
    env_id = "ContinuousFrozenLakeGoal-v0"
    settings = tmp_path / env_id
    settings.mkdir()
    (settings / "args.yml").write_text(yaml.dump({"env": env_id, "env_kwargs": {"goal": "random"}, "eval_env_kwargs": None}))
    (settings / "config.yml").write_text(yaml.dump({"policy": "MultiInputPolicy"}))
    env = gym.make(env_id, goal="random", start="random")
    model = RFPG("MultiInputPolicy", env, learning_starts=150, policy_kwargs={"net_arch": [16]}, seed=0).learn(300)
    model.save(tmp_path / env_id)
    deployed_target.main(tmp_path, 4)
    lines = capsys.readouterr().out.splitlines()[-2:]
    assert ", A: " in lines[0] and ", A-target: " in lines[1]
    shares = [float(line.split(": ")[-1].split("%")[0]) for line in lines]
    assert all(share in (0.0, 25.0, 50.0, 75.0, 100.0) for share in shares)
    # The same episodes: a model whose A-target is A reaches the same goals with both
    model.actor_target.load_state_dict(model.actor.state_dict())
    model.save(tmp_path / env_id)
    deployed_target.main(tmp_path, 4)
    first, second = capsys.readouterr().out.splitlines()[-2:]
    assert first.split(": ")[-1] == second.split(": ")[-1]


def test_the_stalls_study_describes_each_miss(tmp_path, monkeypatch, capsys):
    env = gym.make("ContinuousFrozenLakeGoal-v0", goal="random", start="fixed")
    RFPG("MultiInputPolicy", env, waypoints=True, learning_starts=150, policy_kwargs={"net_arch": [16]}).learn(200).save(
        tmp_path / "model"
    )
    monkeypatch.setattr("sys.argv", ["stalls", str(tmp_path / "model.zip"), "3", "ContinuousFrozenLakeGoal-v0"])
    stalls.main()
    lines = capsys.readouterr().out.splitlines()
    # The share of A's episodes at their goal and of A-target's, then the misses of the model's own deterministic actions
    assert ", A: " in lines[0] and ", A-target: " in lines[1]
    share = float(lines[1 if model_deploys_target(tmp_path) else 0].split(": ")[-1].split("%")[0])
    # One line per miss, and where the first miss is at rest, G(P(s, a)) at its last state
    misses = [line for line in lines if line.startswith("episode ")]
    assert len(misses) == round(3 * (1 - share / 100)) and all("steps, goal" in line for line in misses)
    assert stalls.cell_distance(np.array([0.5, 1.9]), np.array([0.5, 2.5])) == pytest.approx(0.1)
    assert stalls.cell_distance(np.array([0.5, 2.2]), np.array([0.5, 2.5])) == 0.0
