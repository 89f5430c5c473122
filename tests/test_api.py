import inspect

from helpers import ENV_ID
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from sb3_rfpg import RFPG, RFPGPolicy, paper_hyperparams

# Set by RFPG itself, not forwarded
NOT_FORWARDED = {
    "self",
    "sde_support",
    "supported_action_spaces",
    "support_multi_env",
    "use_sde",
    "sde_sample_freq",
    "use_sde_at_warmup",
    "n_steps",
    "monitor_wrapper",
}
# Defaults RFPG changes on purpose (the parent's train_freq is (1, "step"); gamma None: from the time limit)
DIFFERENT_DEFAULTS = {"learning_rate": 1e-3, "learning_starts": 1000, "train_freq": 2, "gamma": None}


def test_signature_forwards_parent_arguments():
    parent = inspect.signature(OffPolicyAlgorithm.__init__).parameters
    ours = inspect.signature(RFPG.__init__).parameters
    assert set(DIFFERENT_DEFAULTS) <= set(parent)
    for name, param in parent.items():
        if name in NOT_FORWARDED:
            continue
        assert name in ours, f"RFPG.__init__ drops the parent argument {name!r}"
        expected = DIFFERENT_DEFAULTS.get(name, param.default)
        assert ours[name].default == expected, f"{name}: default {ours[name].default!r}, expected {expected!r}"
        if name in DIFFERENT_DEFAULTS:
            assert param.default != expected, f"{name} no longer differs from the parent: remove it from DIFFERENT_DEFAULTS"


# RFPG's own options, beyond OffPolicyAlgorithm's and TD3's three (policy_delay, target_policy_noise, target_noise_clip):
# each changes something measurably on a task of the suites (docs/algorithm.md, "Defaults"); the readings of the paper
# that RFPG always makes are class attributes, not options
RFPG_OPTIONS = {
    "exploration_rate",
    "random_action_repeat",
    "n_action_samples",
    "horizon",
    "actor_horizon",
    "target_batch_size",
    "predict_with_target",
    "waypoints",
}
READINGS = ("outcome_bound", "residual_noise", "explore_until_outcome", "imagined_goal_w", "improvement_batch_size")


def test_public_options():
    parent = inspect.signature(OffPolicyAlgorithm.__init__).parameters
    ours = set(inspect.signature(RFPG.__init__).parameters)
    td3 = {"policy_delay", "target_policy_noise", "target_noise_clip"}
    assert ours - set(parent) - td3 - {"_init_setup_model"} == RFPG_OPTIONS
    assert len(RFPG_OPTIONS) <= 8
    for name in READINGS:
        assert name not in ours and name in vars(RFPG), name


def test_docstring_documents_every_argument():
    for name in inspect.signature(RFPG.__init__).parameters:
        if name != "self":
            assert f":param {name}:" in RFPG.__doc__, name
    for name in inspect.signature(RFPGPolicy.__init__).parameters:
        if name != "self":
            assert f":param {name}:" in RFPGPolicy.__doc__, name


def test_paper_preset_is_algorithm_1():
    model = RFPG("MlpPolicy", ENV_ID, **paper_hyperparams())
    assert model.horizon == 1 and model.gamma == 0.9 and model.n_action_samples == 0 and model.target_batch_size == 0
    assert model.policy.n_values == 1
    # The networks see the normalised observation alone: no Fourier features
    assert model.actor.features_extractor.features_dim == 2
    model.learn(150)
