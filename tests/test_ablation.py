import gymnasium as gym
import pytest
import torch as th
from helpers import ENV_ID, TINY
from stable_baselines3.common.vec_env import DummyVecEnv

from benchmarks.readings import AblatedRFPG
from benchmarks.studies import ablation
from benchmarks.suite.registry import ABLATIONS, ALGORITHMS, SUITES


@pytest.mark.parametrize(
    "make_algorithm, kwargs",
    [
        (ablation.separate_special_loss_rfpg, {}),
        (ablation.sampled_target_rfpg, {"horizon": 1}),
        (ablation.best_target_rfpg, {"horizon": 3}),
        (lambda: ablation.oracle_w_rfpg(ENV_ID), {"horizon": 3}),
    ],
)
def test_ablation_variants_train(make_algorithm, kwargs):
    model = make_algorithm()("MlpPolicy", ENV_ID, seed=0, **{**TINY, "n_action_samples": 4, **kwargs})
    model.learn(200)
    assert all(th.isfinite(param).all() for param in model.policy.parameters())


def test_every_variant_builds_a_model():
    # Every arm's keyword arguments are the algorithm's: an option that RFPG no longer has fails here
    for variant in ablation.VARIANTS:
        AblatedRFPG("MlpPolicy", ENV_ID, **{**TINY, **ablation.variant_kwargs(variant)})


@pytest.mark.parametrize("name", sorted(ABLATIONS))
def test_every_arm_of_the_ablation_suite_changes_what_it_names(name):
    # The zoo's -params, evaluated as the zoo does, on top of the lakes' entry ([64, 64] networks)
    algorithm = ALGORITHMS[f"rfpg_{name}"]
    assert f"rfpg_{name}" in SUITES["defaults_ablation"].algorithms and algorithm.algo == "rfpg_ablation"
    kwargs = {key: eval(value) for key, value in algorithm.params.items()}
    model = AblatedRFPG("MlpPolicy", ENV_ID, **{**TINY, "policy_kwargs": dict(net_arch=[64, 64]), **kwargs})
    defaults = AblatedRFPG("MlpPolicy", ENV_ID, **{**TINY, "policy_kwargs": dict(net_arch=[64, 64])})
    changed = {key for key in kwargs if key != "policy_kwargs" and getattr(model, key) != getattr(defaults, key)}
    if "policy_kwargs" in kwargs:
        changed |= {key for key, value in model.policy_kwargs.items() if defaults.policy_kwargs.get(key) != value}
    assert changed, f"{name} changes nothing"


def test_waypoints_at_evaluation_only_are_saved_with_the_model(tmp_path):
    env = DummyVecEnv([lambda: gym.make("ContinuousFrozenLakeGoal-v0", goal="random", start="random")])
    model = AblatedRFPG("MultiInputPolicy", env, waypoints_in_training=False, **TINY)
    assert not model.planner.in_training and AblatedRFPG("MultiInputPolicy", env).planner.in_training
    model.learn(200)
    model.save(tmp_path / "model")
    assert not AblatedRFPG.load(tmp_path / "model", env=env).planner.in_training


def test_holds_from_the_time_limit_on_every_task_or_100_steps_on_every_task(capsys):
    # The 4x4 lake's episodes last at most 100 steps
    model = AblatedRFPG("MlpPolicy", ENV_ID, time_limit_rules=True, verbose=1, **TINY)
    assert model.gamma == pytest.approx(0.98) and model._random_actions.max_repeat == 10
    assert "RFPG: random actions held up to 10 steps on every task" in capsys.readouterr().out
    goal_lake = "ContinuousFrozenLakeGoal-v0"
    assert AblatedRFPG("MultiInputPolicy", goal_lake, **TINY)._random_actions.max_repeat == 10
    held_long = AblatedRFPG("MultiInputPolicy", goal_lake, gamma_from_time_limit=True, **TINY)
    assert held_long.gamma == pytest.approx(0.95) and held_long._random_actions.max_repeat == 100


def test_gamma_from_the_whole_time_limit_on_a_goal_task(capsys):
    goal_lake = DummyVecEnv([lambda: gym.make("ContinuousFrozenLakeGoal8x8-v0", goal="random")])
    model = AblatedRFPG("MultiInputPolicy", goal_lake, episode_discount=True, verbose=1, **TINY)
    # 1 - 2 / T as on the other tasks, for the value targets and the planner's distances alike
    assert model.gamma == model.imagination.gamma == model.planner.gamma == pytest.approx(0.99)
    assert "RFPG: gamma 0.990 from the whole time limit" in capsys.readouterr().out
    # A task without goals, and a gamma of the caller's, keep theirs
    assert AblatedRFPG("MlpPolicy", ENV_ID, episode_discount=True, **TINY).gamma == pytest.approx(0.98)
    assert AblatedRFPG("MultiInputPolicy", goal_lake, episode_discount=True, gamma=0.9, **TINY).gamma == 0.9
