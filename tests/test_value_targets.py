import gymnasium as gym
import pytest
import torch as th
from helpers import ENV_ID, TINY, make_model, nested_equal
from torch.nn.utils import parameters_to_vector

from sb3_rfpg import RFPG, StateQuantitySamples
from sb3_rfpg.policies import BoxNormalizeExtractor


def hand_set_model(horizon: int, special_probs: tuple[float, ...]) -> tuple[RFPG, th.Tensor]:
    """
    RFPG on a hand-set corridor: P moves x one cell right (x -> x + 1), the step from x ends the episode with
    probability special_probs[x], and G-target(x) = x / 10 (the minimum of heads x / 10 and x / 10 + 1).
    """
    model = make_model(horizon=horizon, gamma=0.5, target_policy_noise=0.0, seed=0)
    step = th.tensor([1.0, 0.0])
    probs = th.tensor(special_probs)

    def forward(obs, actions, noise=None):
        # The noise is in P's delta units, which are cells here (half-widths of 1)
        return obs + step if noise is None else obs + step + noise

    def imagine(obs, actions, noise=None):
        return forward(obs, actions, noise), probs[obs[:, 0].long()].reshape(-1, 1)

    model.predictor.imagine = imagine
    model.predictor.forward = forward
    model.value_net_target.forward = lambda obs: th.stack([obs[:, 0] / 10, obs[:, 0] / 10 + 1], dim=1)
    return model, th.zeros((1, 2))


@pytest.mark.parametrize(
    "horizon, special_probs, expected",
    [
        # one step: gamma * G'(s_1)
        (1, (0.0,), 0.5 * 0.1),
        # three steps that never end: gamma^3 * G'(s_3)
        (3, (0.0, 0.0, 0.0), 0.125 * 0.3),
        # the first step surely ends the episode: gamma * G'(s_1), whatever follows
        (3, (1.0, 0.0, 0.0), 0.5 * 0.1),
        # ends at s_1 with 0.25, at s_2 with 0.75 * 0.5, lasts to s_3 with 0.75 * 0.5
        (3, (0.25, 0.5, 0.0), 0.5 * 0.25 * 0.1 + 0.25 * 0.375 * 0.2 + 0.125 * 0.375 * 0.3),
        # the last step's own end probability is not used: G'(s_H) is regressed to w at special states
        (2, (0.0, 1.0), 0.25 * 0.2),
    ],
)
def test_imagined_target_stops_at_special_states(horizon, special_probs, expected):
    model, observations = hand_set_model(horizon, special_probs)
    with th.no_grad():
        target = model._imagined_targets(observations)
    assert target.shape == (1, 1)
    assert target.item() == pytest.approx(expected)


@pytest.mark.parametrize(
    "horizon, residual, expected",
    [
        # one step that the residual takes one cell further: gamma * G'(s + 2)
        (1, 1.0, 0.5 * 0.2),
        # three steps of it: gamma^3 * G'(s + 6)
        (3, 1.0, 0.125 * 0.6),
        # a residual that cancels P's step: the imagined state stays at x = 0
        (3, -1.0, 0.0),
    ],
)
def test_imagined_target_adds_drawn_residuals(horizon, residual, expected):
    # Every imagined step draws a residual from the ones given; with a single one, every draw is that one
    model, observations = hand_set_model(horizon, (0.0,) * 8)
    residuals = th.tensor([[residual, 0.0]])
    with th.no_grad():
        assert model._imagined_targets(observations, residuals).item() == pytest.approx(expected)
        assert model._imagined_targets(observations).item() == pytest.approx(0.5**horizon * horizon / 10)


def test_residual_draws_are_rows_of_the_batch():
    residuals = th.arange(10.0).reshape(5, 2)
    draws = RFPG._draw(residuals, 1000)
    assert draws.shape == (1000, 2)
    # Each draw is one of the rows, and every row is drawn
    rows = {tuple(row.tolist()) for row in draws}
    assert rows == {tuple(row.tolist()) for row in residuals}
    assert RFPG._draw(None, 3) is None


def test_residual_noise_changes_the_update():
    # Switched off, no residual enters the value targets or the actor loss: the same seed then learns something else
    def value_net_after(residual_noise: bool) -> th.Tensor:
        model = make_model(seed=0, residual_noise=residual_noise)
        model.learn(150)
        return parameters_to_vector(model.value_net.parameters()).detach()

    assert not th.equal(value_net_after(True), value_net_after(False))


@pytest.mark.parametrize(
    "outcome_bound, steps_to_outcome, outcome, expected",
    [
        # The stored path reached a target 2 steps on: gamma^2 * 1 beats the imagined gamma * G'(s_1)
        (True, 2, 1.0, 0.25),
        # It reached a target 8 steps on: 0.5^8 is below the imagined target, which stays
        (True, 8, 1.0, 0.5 * 0.1),
        # A failure, or no known outcome: the imagined target stays
        (True, 1, -1.0, 0.5 * 0.1),
        (True, -1, 0.0, 0.5 * 0.1),
        # Switched off, the stored outcome is not read
        (False, 2, 1.0, 0.5 * 0.1),
    ],
)
def test_outcome_bound(outcome_bound, steps_to_outcome, outcome, expected):
    model, observations = hand_set_model(1, (0.0,))
    model.outcome_bound = outcome_bound
    replay_data = StateQuantitySamples(
        observations,
        th.zeros((1, 2)),
        observations,
        th.zeros((1, 1)),
        th.zeros((1, 1)),
        th.tensor([[steps_to_outcome]], dtype=th.int32),
        th.tensor([[outcome]]),
    )
    with th.no_grad():
        assert model._value_targets(replay_data).item() == pytest.approx(expected)


def test_improvement_batch_size():
    # The improvement term samples actions for the first improvement_batch_size states of each batch: the whole
    # batch is the same as None, fewer states change the actor's update
    def actor_after(**kwargs):
        model = make_model(seed=0, n_action_samples=4, policy_delay=1, **kwargs)
        model.learn(150)
        return parameters_to_vector(model.actor.parameters()).detach()

    whole_batch = actor_after(improvement_batch_size=None)
    assert th.equal(actor_after(improvement_batch_size=TINY["batch_size"]), whole_batch)
    assert not th.equal(actor_after(improvement_batch_size=4), whole_batch)


def test_special_state_model_learns_the_lake():
    # P's Ŵ(s, a) learns from the buffer which steps end the episode, with the benchmark's networks: on held-out
    # transitions it finds 81 % of the steps into a hole and all the steps into the goal, and keeps 97 % of the others
    # (with FourierFeaturesExtractor, the default since 0.6: 63 % of the steps into a hole; fewer false ends and more
    # missed holes). Measured on the observation mapped to [-1, 1], the networks' input before 0.6
    env = gym.make(ENV_ID, start="random")
    policy_kwargs = dict(net_arch=[64, 64], features_extractor_class=BoxNormalizeExtractor)
    kwargs = dict(policy_kwargs=policy_kwargs, batch_size=256, horizon=3)
    model = make_model(env, seed=0, learning_starts=4000, buffer_size=4000, **kwargs)
    model.learn(4000)  # uniformly random actions, no updates yet
    model.train(gradient_steps=2000, batch_size=256)
    held_out = make_model(env, seed=1, learning_starts=2000, buffer_size=2000)
    held_out.learn(2000)
    data = held_out.replay_buffer.sample(2000)
    with th.no_grad():
        predicted = (model.predictor.predict_special_logit(data.observations, data.actions) > 0).squeeze(1)
    w, done = data.state_quantities.squeeze(1), data.dones.squeeze(1) > 0
    assert (w < 0).sum() >= 20 and (w > 0).sum() >= 5  # holes and the goal are in the held-out data
    assert predicted[w < 0].float().mean() >= 0.75
    assert predicted[w > 0].float().mean() >= 0.9
    assert (~predicted[(w == 0) & ~done]).float().mean() >= 0.9


@pytest.mark.parametrize("value_target", ["predicted", "best"])
def test_horizon_runs_and_is_deterministic(value_target):
    def train(seed):
        model = make_model(seed=seed, horizon=3, value_target=value_target, n_action_samples=4)
        model.learn(250)
        return model

    model = train(0)
    assert nested_equal(train(0).get_parameters(), model.get_parameters())
    assert all(th.isfinite(param).all() for param in model.predictor.special_net.parameters())
