import gymnasium as gym
import pytest
import torch as th
from helpers import ENV_ID, TINY
from stable_baselines3.common.vec_env import DummyVecEnv

from benchmarks.readings import AblatedRFPG, rules_from_time_limit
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


def test_waypoints_in_training_are_saved_with_the_model(tmp_path):
    env = DummyVecEnv([lambda: gym.make("ContinuousFrozenLakeGoal-v0", goal="random", start="random")])
    model = AblatedRFPG("MultiInputPolicy", env, waypoints=True, waypoints_in_training=True, **TINY)
    assert model.planner.in_training and not AblatedRFPG("MultiInputPolicy", env, waypoints=True).planner.in_training
    model.learn(200)
    model.save(tmp_path / "model")
    assert AblatedRFPG.load(tmp_path / "model", env=env).planner.in_training


@pytest.mark.parametrize(
    "limit, gamma, held", [(20, 0.95, 2), (50, 0.96, 5), (100, 0.98, 10), (200, 0.99, 20), (1000, 0.99, 100)]
)
def test_rules_from_time_limit(limit, gamma, held):
    assert rules_from_time_limit(limit) == pytest.approx((gamma, held))


def test_time_limit_rules_set_gamma_and_the_holds(capsys):
    # The 4x4 lake's episodes last at most 100 steps
    model = AblatedRFPG("MlpPolicy", ENV_ID, time_limit_rules=True, verbose=1, **TINY)
    assert model.gamma == pytest.approx(0.98) and model._random_actions.max_repeat == 10
    assert "RFPG: time limit 100: gamma 0.980, random actions held up to 10 steps" in capsys.readouterr().out
    assert AblatedRFPG("MlpPolicy", ENV_ID, **TINY).gamma == 0.99
    gamma_alone = AblatedRFPG("MlpPolicy", ENV_ID, gamma_from_time_limit=True, **TINY)
    assert gamma_alone.gamma == pytest.approx(0.98) and gamma_alone._random_actions.max_repeat == 100
