"""The RL Zoo side of the benchmarks: the hyperparameter files, the zoo's train and enjoy, the sampler."""

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import optuna
import pytest
import rl_zoo3
import yaml

from benchmarks import suite
from benchmarks.enjoy import main as enjoy_main
from benchmarks.train import main as train_main
from benchmarks.train import with_default_config, with_variant
from benchmarks.zoo import HYPERPARAMS, VARIANTS, config_entries, register_rfpg, sample_rfpg_params
from sb3_rfpg import RFPG, paper_hyperparams

matplotlib.use("Agg")

ROOT = Path(__file__).parent.parent
LAKE = "ContinuousFrozenLake-v0"
ENV_IDS = [LAKE, "ContinuousFrozenLake8x8-v0"]
# One file per algorithm; each variant of its file is a config of its own, <algo>_<variant>
FILES = {path.stem: yaml.safe_load(path.read_text()) for path in HYPERPARAMS.glob("*.yml")}
CONFIGS = sorted([*FILES, *(f"{algo}_{variant}" for algo, entries in FILES.items() for variant in entries.get(VARIANTS, {}))])
# The goal-conditioned tasks' configs follow the zoo's FetchReach protocol, not the lakes' (test_goal_configs)
GOAL_CONFIGS = [config for config in CONFIGS if config.endswith("_goals")]
# The zoo's tuned settings for Gymnasium's tasks, where it has them (test_zoo_tuned_configs)
ZOO_CONFIGS = ["sac_env", "tqc_env"]
# RFPG's defaults on every task (test_defaults_config_holds_no_tuning)
LAKE_CONFIGS = [config for config in CONFIGS if config not in (*GOAL_CONFIGS, *ZOO_CONFIGS, "rfpg_defaults")]
# SAC under DDPG's reward designs (the rewards_sac suite); sac.yml's goal variant is also the horizon suite's, on both lakes
SAC_DESIGNS = ("sac_shaped", "sac_shaped_weak", "sac_shaped_l1", "sac_goal_w3", "sac_potential")
ENVIRON = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def train_args(algo: str, log_folder: Path, n_timesteps: int = 300, seed: int = 0) -> list[str]:
    """Zoo arguments of a tiny run, with learning switched on after 100 steps."""
    return [
        *("--algo", algo, "--env", LAKE, "-conf", str(HYPERPARAMS / f"{algo}.yml"), "--seed", str(seed)),
        *("-n", str(n_timesteps), "--eval-freq", "150", "--eval-episodes", "2", "--eval-env-kwargs", "start:'fixed'"),
        *("--num-threads", "1", "--device", "cpu", "--verbose", "0", "-f", str(log_folder), "-params", "learning_starts:100"),
    ]


@pytest.mark.parametrize("config", LAKE_CONFIGS)
def test_hyperparams_files(config):
    hyperparams = config_entries(config)
    lakes = [env_id for env_id in hyperparams if env_id in suite.LAKES]
    goal = "_her" in config
    expected = [suite.GOAL_LAKES[env_id] for env_id in ENV_IDS] if goal else [] if config.endswith("_ou") else ENV_IDS
    # The reward designs that only the rewards suites (one lake) use have one entry
    one_lake = ("ddpg_shaped_weak", "ddpg_shaped_l1", *SAC_DESIGNS)
    assert lakes == ([LAKE] if config in one_lake else expected)
    for env_id, entry in hyperparams.items():
        # The protocol every algorithm of the benchmark shares
        assert entry["policy"] == ("MultiInputPolicy" if goal else "MlpPolicy")
        assert (entry.get("replay_buffer_class") == "HerReplayBuffer") == goal
        policy_kwargs = eval(entry["policy_kwargs"])
        # The baselines have wider networks on CartPole, but for the OU variants' earlier rows; RFPG has its defaults'
        wide = env_id == suite.CARTPOLE and not config.endswith("_ou") and config != "rfpg"
        assert policy_kwargs.pop("net_arch") == ([256, 256] if wide else [64, 64])
        # The paper's Algorithm 1 has one value network of the observation alone (test_paper_config_is_the_paper_preset);
        # on the lander P predicts standardised changes (docs/algorithm.md, "Standardised changes")
        lander = config == "rfpg" and env_id == suite.LUNAR_LANDER
        expected_kwargs = dict(standardize_deltas=True) if lander else {}
        assert policy_kwargs == (expected_kwargs if config != "rfpg_paper" else paper_hyperparams()["policy_kwargs"])
        assert entry["batch_size"] == 256
        if config.startswith(("ddpg", "td3", "rfpg_ou")):
            noise = ("ornstein-uhlenbeck", 0.5) if config.endswith("_ou") else ("normal", 0.1)
            assert (entry["noise_type"], entry["noise_std"]) == noise
        if config == "rfpg":
            # Everything else is RFPG's own default (the ou variant is the tuned one), CartPole's included, but for plain
            # epsilon-greedy and A-target's deterministic actions on the lander (docs/algorithm.md, "Survival tasks")
            protocol = {"n_timesteps", "policy", "policy_kwargs", "batch_size", "learning_starts", "env_kwargs"}
            survival = {"random_action_repeat", "predict_with_target"} if lander else set()
            assert set(entry) <= protocol | {"gamma"} | survival
            assert entry.get("random_action_repeat", 1) == 1
        if env_id in suite.LAKES:
            assert entry["learning_starts"] == 1000
            assert entry["n_timesteps"] == (20_000 if env_id in (LAKE, suite.GOAL_LAKES[LAKE]) else 40_000)
            assert entry["env_kwargs"]["start"] == "random"
            # <learner>_<design>[_<variant>]: ddpg_goal_w3 is a goal-distance design
            design = config.split("_")[1] if "_" in config else ""
            reward = {"shaped": "shaped", "goal": "goal_distance", "potential": "potential"}.get(design, "sparse")
            assert entry["env_kwargs"].get("reward", "sparse") == reward
        else:
            assert env_id.startswith("RewardFree") and "env_kwargs" not in entry


def test_defaults_config_holds_no_tuning():
    # Each task's entry holds what the task fixes, the same as in its tuned config, and no setting of RFPG's
    defaults = config_entries("rfpg_defaults")
    tuned = {
        **config_entries("rfpg"),
        **config_entries("rfpg_goals"),
    }
    task_keys = ("n_timesteps", "policy", "env_kwargs", "env_wrapper")
    # The 8x8 goal lake has no tuned config: only the mazes suite runs it, with the defaults
    lake8 = suite.TASKS[suite.RANDOM_GOAL_LAKE8].env_id
    assert set(defaults) - set(tuned) == {lake8}
    for env_id, entry in defaults.items():
        assert set(entry) <= set(task_keys), env_id
        if env_id != lake8:
            assert entry == {key: tuned[env_id][key] for key in task_keys if key in tuned[env_id]}, env_id
    steps = suite.GOAL_TASK_STEPS[suite.RANDOM_GOAL_LAKE8]
    assert defaults[lake8] == {**defaults[suite.TASKS[suite.RANDOM_GOAL_LAKE].env_id], "n_timesteps": steps}


def test_zoo_tuned_configs():
    # SAC's MountainCar entry is the zoo's tuned one; the zoo has no continuous CartPole, which has the suite's protocol
    # and SAC's default networks
    zoo = yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / "sac.yml").read_text())
    sac_env = config_entries("sac_env")
    assert sac_env[suite.MOUNTAIN_CAR] == zoo["MountainCarContinuous-v0"]
    protocol = {"n_timesteps": 20_000, "policy": "MlpPolicy", "batch_size": 256, "learning_starts": 1000}
    assert sac_env[suite.CARTPOLE] == {**protocol, "policy_kwargs": "dict(net_arch=[256, 256])"}
    # The lander's are the zoo's, SAC's and TQC's, in the lunar suite's budget
    budget = suite.SUITES["lunar"].n_timesteps[suite.LUNAR_LANDER]
    tqc_zoo = yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / "tqc.yml").read_text())
    tqc_env = config_entries("tqc_env")
    for tuned, config in ((zoo, sac_env), (tqc_zoo, tqc_env)):
        assert config[suite.LUNAR_LANDER] == {**tuned["LunarLanderContinuous-v3"], "n_timesteps": budget}


@pytest.mark.parametrize("config", SAC_DESIGNS)
def test_sac_reward_designs_are_ddpgs(config):
    # Claim (2) for SAC: sac.yml's settings, with the training env of DDPG's config of the same design
    entry = config_entries(config)[LAKE]
    sac = config_entries("sac")[LAKE]
    ddpg = config_entries(config.replace("sac", "ddpg", 1))[LAKE]
    assert entry == {**sac, "env_kwargs": ddpg["env_kwargs"]}


@pytest.mark.parametrize("name", sorted(suite.SUITES))
def test_every_suite_has_its_configs(name):
    # plan() reads the config entry of every run
    runs = suite.plan(suite.SUITES[name])
    assert len(runs) == len({(run.key, run.env_id, run.seed) for run in runs})
    # Only claim (2)'s suites (DDPG's and SAC's) compare their baselines as reward designs of one learner
    assert suite.SUITES[name].reward_designs == (name in ("rewards", "rewards_sac"))
    for run in runs:
        assert run.hyperparams == {**suite.SUITES[name].hyperparams, **run.algorithm.params}
        assert ("--eval-env-kwargs" in run.command(ROOT)) == (run.gym_id in suite.LAKES)
        assert ("--env-kwargs" in run.command(ROOT)) == (run.env_id in suite.TASKS)


def test_rfpg_sampler():
    register_rfpg()
    trial = optuna.trial.FixedTrial(
        {
            "one_minus_gamma": 0.05,
            "batch_size_pow": 6,
            "learning_rate": 1e-3,
            "tau": 0.01,
            "exploration_rate": 0.2,
            "net_arch": "small",
        }
    )
    kwargs = sample_rfpg_params(trial, n_actions=2, n_envs=1, additional_args={})
    assert kwargs["batch_size"] == 64 and kwargs["gamma"] == pytest.approx(0.95)
    assert kwargs["policy_kwargs"] == {"net_arch": [64, 64]}
    model = RFPG("MlpPolicy", gym.make(LAKE), **kwargs)
    assert model.exploration_rate == 0.2 and model.tau == 0.01


def test_train_rfpg(tmp_path):
    train_main(train_args("rfpg", tmp_path))
    run = tmp_path / "rfpg" / f"{LAKE}_1"
    model = RFPG.load(run / f"{LAKE}.zip", device="cpu")
    assert model.num_timesteps == 300 and model._n_updates > 0
    with np.load(run / "evaluations.npz") as evaluations:
        assert list(evaluations["timesteps"]) == [150, 300]
        # The env reports info["is_success"], so the zoo's EvalCallback stores the successes
        assert evaluations["successes"].shape == (2, 2)
    config = yaml.load((run / LAKE / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    args = yaml.load((run / LAKE / "args.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert config["env_kwargs"] == {"start": "random"} and args["eval_env_kwargs"] == {"start": "fixed"}


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_her_through_the_zoo(tmp_path, algo):
    # HER + SAC and TQC + HER on the goal-conditioned lake, a few hundred steps through the zoo entry point
    goal_lake = suite.GOAL_LAKES[LAKE]
    args = train_args(algo, tmp_path)
    args[args.index(LAKE)] = goal_lake
    train_main([*args, "--variant", "her"])
    model_file = tmp_path / algo / f"{goal_lake}_1" / f"{goal_lake}.zip"
    assert model_file.is_file()
    with np.load(tmp_path / algo / f"{goal_lake}_1" / "evaluations.npz") as evaluations:
        assert evaluations["successes"].shape == (2, 2)


def test_train_defaults_to_the_project_config(tmp_path):
    # The zoo's usual call, without -conf: the project's config for our algorithms and env ids, the zoo's own otherwise
    for algo in ("rfpg", "ddpg", "td3", "sac"):
        args = ["--algo", algo, "--env", LAKE]
        assert with_default_config(args) == [*args, "-conf", str(HYPERPARAMS / f"{algo}.yml")]
    for args in (
        ["--algo", "rfpg", "--env", LAKE, "-conf", "mine.yml"],
        ["--algo", "rfpg", "--env", LAKE, "--conf-file", "mine.yml"],
        ["--algo", "ppo", "--env", "CartPole-v1"],
        ["--algo", "ddpg", "--env", "Pendulum-v1"],
    ):
        assert with_default_config(args) == args
    args = train_args("rfpg", tmp_path, n_timesteps=150)
    conf = args.index("-conf")
    train_main(args[:conf] + args[conf + 2 :])
    config = yaml.load((tmp_path / "rfpg" / f"{LAKE}_1" / LAKE / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert config["env_kwargs"] == {"start": "random"}


def test_a_variant_trains_with_its_entry(tmp_path):
    # The zoo gets a file with the variant's entry alone, in its own format
    args = ["--algo", "ddpg", "--env", LAKE, "--seed", "0", "--variant", "shaped"]
    entry_args = with_variant(args, tmp_path)
    assert entry_args[:4] == ["--algo", "ddpg", "--env", LAKE] and "--variant" not in entry_args
    entry = yaml.safe_load(Path(entry_args[entry_args.index("-conf") + 1]).read_text())
    assert entry == {LAKE: config_entries("ddpg_shaped")[LAKE]} and entry[LAKE]["env_kwargs"]["reward"] == "shaped"
    assert with_variant(args[:-2], tmp_path) == args[:-2]
    with pytest.raises(SystemExit, match=r"has no variant 'shaped_twice'; its variants: .*shaped_l1"):
        with_variant([*args[:-1], "shaped_twice"], tmp_path)
    with pytest.raises(SystemExit, match="has no entry for CartPole-v1"):
        with_variant(["--algo", "ddpg", "--env", "CartPole-v1", "--variant", "shaped"], tmp_path)


def test_zoo_module_is_not_an_entry_point():
    result = subprocess.run(
        [sys.executable, "-m", "benchmarks.zoo", "train"], cwd=ROOT, env=ENVIRON, capture_output=True, text=True
    )
    assert result.returncode != 0
    assert "python -m benchmarks.train" in result.stderr


@pytest.mark.parametrize("algo", ["rfpg", "ddpg"])
def test_train_and_enjoy(tmp_path, algo, capsys):
    train_main(train_args(algo, tmp_path))
    assert (tmp_path / algo / f"{LAKE}_1" / f"{LAKE}.zip").is_file()
    capsys.readouterr()
    enjoy_main(["--algo", algo, "--env", LAKE, "-f", str(tmp_path), "--no-render", "-n", "120", "--num-threads", "1"])
    assert "Episode Length" in capsys.readouterr().out


@pytest.mark.slow
def test_optimize_two_workers_share_a_journal(tmp_path):
    storage = tmp_path / "study.log"
    workers = [
        subprocess.Popen(
            [
                *(sys.executable, "-m", "benchmarks.train", *train_args("rfpg", tmp_path / f"worker_{worker}", seed=worker)),
                *("-optimize", "--n-trials", "1", "--n-evaluations", "1", "--sampler", "random", "--pruner", "none"),
                *("--storage", str(storage), "--study-name", "rfpg-lake", "--no-optim-plots"),
            ],
            cwd=ROOT,
            env=ENVIRON,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        for worker in range(2)
    ]
    for worker in workers:
        output, _ = worker.communicate(timeout=300)
        assert worker.returncode == 0, output
    study = optuna.load_study(
        study_name="rfpg-lake",
        storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(storage))),
    )
    trials = study.get_trials(states=[optuna.trial.TrialState.COMPLETE])
    assert len(trials) == 2
    assert all("exploration_rate" in trial.params for trial in trials)


@pytest.mark.parametrize("config", GOAL_CONFIGS)
def test_goal_configs(config):
    hyperparams = config_entries(config)
    tasks = {suite.TASKS[name].env_id if name in suite.TASKS else name: name for name in suite.GOAL_TASK_STEPS}
    lake8 = suite.TASKS[suite.RANDOM_GOAL_LAKE8].env_id
    # The tuned RFPG has no entry for the 8x8 goal lake, which only the mazes suite runs, with RFPG's defaults
    assert set(hyperparams) == set(tasks) - ({lake8} if config == "rfpg_goals" else set())
    goal_lakes = (suite.TASKS[suite.RANDOM_GOAL_LAKE].env_id, lake8)
    for env_id, entry in hyperparams.items():
        assert entry["policy"] == "MultiInputPolicy"
        assert entry["n_timesteps"] == suite.GOAL_TASK_STEPS[tasks[env_id]]
        maze = env_id.startswith("PointMaze")
        if env_id == lake8:
            # The suite's PointMaze settings, every algorithm alike
            assert (entry["gamma"], eval(entry["policy_kwargs"])["net_arch"]) == (0.99, [256, 256])
        elif not maze:
            # The zoo's FetchReach protocol, every algorithm alike
            assert (entry["batch_size"], entry["learning_starts"], entry["gamma"]) == (256, 1000, 0.95)
            # FetchPush's networks are wider, every algorithm alike
            assert eval(entry["policy_kwargs"])["net_arch"] == ([256, 256] if env_id == suite.FETCH_PUSH else [64, 64])
        else:
            # The suite's PointMaze networks, every algorithm alike
            assert eval(entry["policy_kwargs"])["net_arch"] == [256, 256]
        assert entry.get("normalize", False) == (env_id not in goal_lakes)
        wrapper = entry.get("env_wrapper")
        if config == "rfpg_goals":
            # RFPG relabels with its own buffer, the default for Dict observations; w within PointMaze's own 0.45
            assert "replay_buffer_class" not in entry
            if maze:
                assert wrapper == [{"sb3_rfpg.GoalStateQuantityWrapper": {"distance_threshold": 0.45}}]
            else:
                assert (wrapper == "sb3_rfpg.GoalStateQuantityWrapper") == (env_id in (suite.FETCH_REACH, suite.FETCH_PUSH))
        else:
            assert entry["replay_buffer_class"] == "HerReplayBuffer"
            assert eval(entry["replay_buffer_kwargs"]) == {"goal_selection_strategy": "future", "n_sampled_goal": 4}
            # The zoo's success rate reads info["is_success"], which PointMaze calls "success"
            assert (wrapper == "benchmarks.goal_envs.IsSuccessInfoWrapper") == maze


def test_paper_config_is_the_paper_preset():
    config = config_entries("rfpg_paper")
    expected = paper_hyperparams()
    for env_id, hyperparams in config.items():
        policy_kwargs = eval(hyperparams["policy_kwargs"])
        assert policy_kwargs.pop("net_arch") == [64, 64], env_id
        assert policy_kwargs == expected["policy_kwargs"], env_id
        assert {key: hyperparams[key] for key in expected if key != "policy_kwargs"} == {
            key: value for key, value in expected.items() if key != "policy_kwargs"
        }, env_id
