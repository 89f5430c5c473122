from functools import partial

import numpy as np
import pytest
import torch as th
from helpers import ENV_ID, nested_equal
from helpers import make_model as make_rfpg
from stable_baselines3.common.logger import configure

from sb3_rfpg import RFPG
from sb3_rfpg.novelty import DisagreementNet, NoveltyNet, NoveltyPolicy, NoveltyRFPG

make_model = partial(make_rfpg, algorithm=NoveltyRFPG)


def test_rfpg_has_no_novelty_networks():
    model = make_rfpg(seed=0)
    assert not hasattr(model, "novelty_net") and len(model.policy.trained_networks) == 3
    assert len(make_model(seed=0).policy.trained_networks) == 5


def test_novelty_is_highest_where_no_state_was_seen():
    # Distilled on the left half of the 4x4 lake, the random network is matched there and not on the right half
    th.manual_seed(0)
    model = make_model(seed=0, novelty_coef=1.0)
    novelty_net = model.novelty_net
    assert isinstance(novelty_net, NoveltyNet)
    seen = th.rand((256, 2)) * th.tensor([2.0, 4.0])
    unseen = seen + th.tensor([2.0, 0.0])
    for _ in range(300):
        loss = novelty_net(seen).mean()
        novelty_net.optimizer.zero_grad()
        loss.backward()
        novelty_net.optimizer.step()
    with th.no_grad():
        assert novelty_net(unseen).mean() > 2 * novelty_net(seen).mean()
    # The random network is not trained
    assert not any(parameter.requires_grad for parameter in novelty_net.random_net.parameters())


def test_disagreement_is_highest_where_no_transition_was_seen():
    # Trained on the moves of the left half of the 4x4 lake, the members agree there and not on the right half
    th.manual_seed(0)
    model = make_model(seed=0, novelty_coef=1.0, novelty_source="disagreement")
    novelty_net = model.novelty_net
    assert isinstance(novelty_net, DisagreementNet) and novelty_net.n_members == 5
    seen = th.rand((256, 2)) * th.tensor([2.0, 4.0])
    actions = th.rand((256, 2)) * 2 - 1
    for _ in range(300):
        loss, disagreement = novelty_net.loss(seen, actions, seen + 0.1 * actions)
        novelty_net.optimizer.zero_grad()
        loss.backward()
        novelty_net.optimizer.step()
    with th.no_grad():
        # What loss measures on the transitions is what forward measures
        th.testing.assert_close(novelty_net(seen, actions), novelty_net.loss(seen, actions, seen)[1])
        assert novelty_net(seen + th.tensor([2.0, 0.0]), actions).mean() > 2 * novelty_net(seen, actions).mean()
    assert disagreement.shape == (256, 1) and not disagreement.requires_grad


def test_disagreement_needs_two_members():
    model = make_model(seed=0, novelty_coef=1.0, novelty_source="disagreement")
    with pytest.raises(ValueError, match="2 members"):
        DisagreementNet(**model.policy._net_kwargs("pn"), n_members=1)


def test_novelty_weight_decays_with_stored_targets():
    model = make_model(seed=0, novelty_coef=2.0, novelty_half_life=4.0)
    buffer = model.replay_buffer
    buffer.pos = 20
    for n_targets, weight in ((0, 2.0), (4, 1.0), (12, 0.5)):
        buffer.state_quantities[:20] = 0.0
        buffer.state_quantities[:n_targets] = 1.0
        buffer.state_quantities[n_targets : n_targets + 3] = -1.0  # failures do not count
        buffer._target_indices = None
        assert model._novelty_weight() == pytest.approx(weight)


def test_novelty_value_targets():
    # U(s) regresses to (1 - gamma) u(s') + gamma U-target(s'), u relative to the running mean of the batch errors
    model = make_model(seed=0, novelty_coef=1.0, gamma=0.9)
    model.novelty_value_target.forward = lambda obs: th.full((len(obs), 1), 0.5)
    errors = th.tensor([[1.0], [3.0]])
    next_observations = th.zeros((2, 2))
    targets = model._novelty_value_targets(errors, next_observations)
    # The first batch sets the scale: its mean error, 2
    th.testing.assert_close(targets, 0.1 * errors / 2.0 + 0.9 * 0.5)
    targets = model._novelty_value_targets(th.tensor([[4.0], [4.0]]), next_observations)
    scale = 0.99 * 2.0 + 0.01 * 4.0
    assert model._novelty_scale == pytest.approx(scale)
    th.testing.assert_close(targets, th.full((2, 1), 0.1 * 4.0 / scale + 0.9 * 0.5))


def test_novelty_acts_from_learning_starts():
    # No all-random phase until the first outcome: A acts from learning_starts on, with the schedule's epsilon
    model = make_model(
        "RewardFreeMountainCarContinuous-v0", novelty_coef=1.0, exploration_rate=0.0, learning_starts=50, seed=0
    )
    model.learn(150)
    assert not model._outcome_known and model.current_exploration_rate == 0.0
    buffer = model.replay_buffer
    with th.no_grad():
        policy_actions = model.actor(th.as_tensor(buffer.observations[50:150, 0])).numpy()
    # A changes at every gradient step: an action of A at step t is close to A's, not random
    assert np.abs(buffer.actions[50:150, 0] - policy_actions).max() < 0.5


@pytest.mark.parametrize("source", ["rnd", "disagreement"])
def test_novelty_trains_and_logs(tmp_path, source):
    model = make_model(ENV_ID, novelty_coef=1.0, novelty_source=source, seed=0, learning_starts=50)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    before = [parameter.detach().clone() for parameter in model.novelty_value_target.parameters()]
    model.learn(200)
    logged = model.logger.name_to_value
    assert {"train/novelty_loss", "train/novelty_value_loss", "train/novelty_weight"} <= set(logged)
    assert model._novelty_scale > 0
    # U-target follows U softly
    after = list(model.novelty_value_target.parameters())
    assert not all(th.equal(a, b) for a, b in zip(before, after, strict=True))


@pytest.mark.parametrize(
    "kwargs", [dict(novelty_coef=0.0), dict(novelty_coef=-0.1), dict(novelty_half_life=0.0), dict(novelty_source="count")]
)
def test_invalid_novelty_arguments(kwargs):
    with pytest.raises(ValueError, match="novelty"):
        make_model(**kwargs)


def test_invalid_novelty_networks():
    model = make_model(seed=0)
    with pytest.raises(ValueError, match="novelty must be one of"):
        NoveltyPolicy(model.observation_space, model.action_space, lambda _: 1e-3, novelty=True)


def test_save_load_keeps_the_novelty_networks(tmp_path):
    model = make_model(seed=0, novelty_coef=0.5, novelty_half_life=3.0, novelty_source="disagreement", learning_starts=50)
    model.learn(150)
    model.save(tmp_path / "novelty.zip")
    loaded = NoveltyRFPG.load(tmp_path / "novelty.zip")
    assert (loaded.novelty_coef, loaded.novelty_half_life, loaded.novelty_source) == (0.5, 3.0, "disagreement")
    assert isinstance(loaded.novelty_net, DisagreementNet) and loaded._novelty_scale == model._novelty_scale > 0
    for name in ("novelty_net", "novelty_value"):
        saved, restored = getattr(model, name).optimizer.state_dict(), getattr(loaded, name).optimizer.state_dict()
        assert nested_equal(saved["state"], restored["state"]), name
    loaded.set_env(model.get_env())
    loaded.learn(50)
    # Each algorithm says which one reads the other's model
    with pytest.raises(ValueError, match=r"a model of NoveltyRFPG, not of RFPG: sb3_rfpg.NoveltyRFPG.load reads it"):
        RFPG.load(tmp_path / "novelty.zip")
    make_rfpg(seed=0).save(tmp_path / "rfpg.zip")
    with pytest.raises(ValueError, match=r"a model of RFPG, not of NoveltyRFPG: sb3_rfpg.RFPG.load reads it"):
        NoveltyRFPG.load(tmp_path / "rfpg.zip")
