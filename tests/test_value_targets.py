import gymnasium as gym
import pytest
import torch as th
from helpers import ENV_ID, TINY, make_model, nested_equal, with_readings
from torch.nn.utils import parameters_to_vector

from sb3_rfpg import RFPG, StateQuantitySamples
from sb3_rfpg.features import BoxNormalizeExtractor
from sb3_rfpg.imagination import draw_residuals
from sb3_rfpg.targets import TrainingBatch, imagined_value, outcome_bounded


def hand_set_model(horizon: int, delta: tuple[float, float], special_logit: float) -> RFPG:
    """
    RFPG on the 4x4 lake whose P moves every state by ``delta`` (in P's delta units: half-widths of 2 cells) and ends
    every step with probability sigmoid(special_logit), whatever the state and action: the last layers of P's two
    networks are set by hand.
    """
    model = make_model(horizon=horizon, target_policy_noise=0.0, seed=0)
    with th.no_grad():
        for network, bias in ((model.predictor.delta_net, delta), (model.predictor.special_net, (special_logit,))):
            network[-1].weight.zero_()
            network[-1].bias.copy_(th.tensor(bias))
    return model


@pytest.mark.parametrize(
    "special_probs, expected",
    [
        # one step: gamma * G'(s_1)
        ((), 0.5 * 0.1),
        # three steps that never end: gamma^3 * G'(s_3)
        ((0.0, 0.0), 0.125 * 0.3),
        # the first step surely ends the episode: gamma * G'(s_1), whatever follows
        ((1.0, 0.0), 0.5 * 0.1),
        # ends at s_1 with 0.25, at s_2 with 0.75 * 0.5, lasts to s_3 with 0.75 * 0.5
        ((0.25, 0.5), 0.5 * 0.25 * 0.1 + 0.25 * 0.375 * 0.2 + 0.125 * 0.375 * 0.3),
        # the last step has no end probability: G'(s_H) is regressed to w at special states
        ((0.0,), 0.25 * 0.2),
    ],
)
def test_imagined_value_stops_at_special_states(special_probs, expected):
    # G'(s_k) = k / 10 along the rollout, gamma = 0.5
    horizon = len(special_probs) + 1
    values = (th.arange(1, horizon + 1, dtype=th.float32) / 10).reshape(horizon, 1, 1)
    end_probabilities = th.tensor(special_probs).reshape(horizon - 1, 1, 1)
    target = imagined_value(values, end_probabilities, gamma=0.5)
    assert target.shape == (1, 1)
    assert target.item() == pytest.approx(expected)


def test_imagined_value_is_per_state():
    # Two states of a batch: one whose first step ends the episode, one that goes on to s_2
    values = th.tensor([[[1.0], [1.0]], [[0.0], [0.5]]])
    end_probabilities = th.tensor([[[1.0], [0.0]]])
    assert imagined_value(values, end_probabilities, gamma=0.9).squeeze(1).tolist() == pytest.approx([0.9, 0.81 * 0.5])


@pytest.mark.parametrize("horizon", [1, 3])
def test_imagine_follows_the_prediction_network(horizon):
    # P moves x by one cell (half a half-width) per step and ends each step with probability sigmoid(0) = 0.5
    model = hand_set_model(horizon, delta=(0.5, 0.0), special_logit=0.0)
    observations = th.tensor([[0.5, 0.5], [1.5, 2.5]])
    with th.no_grad():
        states, end_probabilities, _ = model.imagination.rollout(observations)
    steps = th.arange(1, horizon + 1, dtype=th.float32).reshape(-1, 1, 1)
    # One cell to the right per step, clipped to the lake's edge at 4
    expected = (observations + steps * th.tensor([1.0, 0.0])).clamp(max=4.0)
    assert th.allclose(states, expected)
    assert end_probabilities.shape == (horizon - 1, 2, 1)
    assert th.allclose(end_probabilities, th.full_like(end_probabilities, 0.5))


@pytest.mark.parametrize(
    "horizon, residual, expected_x",
    [
        # one step that the residual takes one cell further: x + 2
        (1, 0.5, 2.5),
        # three steps of it, clipped to the lake's edge at 4
        (3, 0.5, 4.0),
        # a residual that cancels P's step: the imagined state stays where it is
        (3, -0.5, 0.5),
    ],
)
def test_imagine_adds_drawn_residuals(horizon, residual, expected_x):
    # Every imagined step draws a residual from the ones given; with a single one, every draw is that one
    model = hand_set_model(horizon, delta=(0.5, 0.0), special_logit=0.0)
    with th.no_grad():
        states = model.imagination.rollout(th.tensor([[0.5, 0.5]]), th.tensor([[residual, 0.0]])).states
    assert states[-1, 0].tolist() == pytest.approx([expected_x, 0.5])


def test_residual_draws_are_rows_of_the_batch():
    residuals = th.arange(10.0).reshape(5, 2)
    draws = draw_residuals(residuals, 1000)
    assert draws.shape == (1000, 2)
    # Each draw is one of the rows, and every row is drawn
    rows = {tuple(row.tolist()) for row in draws}
    assert rows == {tuple(row.tolist()) for row in residuals}
    assert draw_residuals(None, 3) is None


def test_residual_noise_changes_the_update():
    # Switched off, no residual enters the value targets or the actor loss: the same seed then learns something else
    def value_net_after(residual_noise: bool) -> th.Tensor:
        model = make_model(algorithm=with_readings(residual_noise=residual_noise), seed=0)
        model.learn(150)
        return parameters_to_vector(model.value_net.parameters()).detach()

    assert not th.equal(value_net_after(True), value_net_after(False))


@pytest.mark.parametrize(
    "steps_to_outcome, outcome, expected",
    [
        # The stored path reached a target 2 steps on: gamma^2 * 1 beats the imagined target 0.05
        (2, 1.0, 0.25),
        # It reached a target 8 steps on: 0.5^8 is below the imagined target, which stays
        (8, 1.0, 0.05),
        # A failure, or no known outcome: the imagined target stays
        (1, -1.0, 0.05),
        (-1, 0.0, 0.05),
    ],
)
def test_outcome_bound(steps_to_outcome, outcome, expected):
    bounded = outcome_bounded(
        th.tensor([[0.05]]), th.tensor([[steps_to_outcome]], dtype=th.int32), th.tensor([[outcome]]), gamma=0.5
    )
    assert bounded.item() == pytest.approx(expected)


@pytest.mark.parametrize("outcome_bound", [True, False])
def test_value_targets_read_the_outcome_bound(outcome_bound):
    # P stays put and G' is about 0 at initialisation: a stored target one step on bounds the target at gamma
    model = hand_set_model(1, delta=(0.0, 0.0), special_logit=0.0)
    model.outcome_bound = outcome_bound
    observations = th.tensor([[0.5, 0.5]])
    samples = StateQuantitySamples(
        observations,
        th.zeros((1, 2)),
        observations,
        th.zeros((1, 1)),
        th.zeros((1, 1)),
        th.tensor([[1]], dtype=th.int32),
        th.tensor([[1.0]]),
    )
    with th.no_grad():
        target = model._value_targets(TrainingBatch(samples, 1)).item()
    assert (target == pytest.approx(model.gamma)) == outcome_bound


def test_improvement_batch_size():
    # The improvement term samples actions for the first improvement_batch_size states of each batch: the whole
    # batch is the same as None, fewer states change the actor's update
    def actor_after(improvement_batch_size):
        algorithm = with_readings(improvement_batch_size=improvement_batch_size)
        model = make_model(algorithm=algorithm, seed=0, n_action_samples=4, policy_delay=1)
        model.learn(150)
        return parameters_to_vector(model.actor.parameters()).detach()

    whole_batch = actor_after(improvement_batch_size=None)
    assert th.equal(actor_after(improvement_batch_size=TINY["batch_size"]), whole_batch)
    assert not th.equal(actor_after(improvement_batch_size=4), whole_batch)


@pytest.mark.slow
def test_special_state_model_learns_the_lake():
    # P's Ŵ(s, a) learns from the buffer which steps end the episode, with the benchmark's networks: on held-out
    # transitions it finds 81 % of the steps into a hole and all the steps into the goal, and keeps 97 % of the others.
    # Measured on the observation mapped to [-1, 1] (with the default FourierFeaturesExtractor: 63 % of the steps into a
    # hole; fewer false ends and more missed holes)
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


def test_policy_rollout_value_follows_the_action_network_through_p():
    # P moves x one cell right per step and ends each step with probability 0.5; G rates a state x / 10
    model = hand_set_model(horizon=3, delta=(0.5, 0.0), special_logit=0.0)
    model.imagination.actor_horizon = 3
    model.imagination.action_values = lambda states, value_net: states[:, :1] / 10
    value = model.imagination.policy_value(th.tensor([[0.5, 0.5]]), th.zeros((1, 2)), model.value_net)
    # s_1, s_2, s_3 at x = 1.5, 2.5, 3.5; the episode ends at s_1 with 0.5, at s_2 with 0.25, lasts to s_3 with 0.25
    gamma = model.gamma
    expected = gamma * 0.5 * 0.15 + gamma**2 * 0.25 * 0.25 + gamma**3 * 0.25 * 0.35
    assert value.item() == pytest.approx(expected, rel=1e-5)
    # The policy-improvement term ranks its sampled actions by the same rollout value
    with th.no_grad():
        _, sampled_values = model.imagination.best_sampled_actions(th.tensor([[0.5, 0.5]]), model.value_net)
    assert sampled_values.item() == pytest.approx(expected, rel=1e-5)


def test_policy_rollout_value_ends_where_p_predicts_an_end():
    # An imagined step one cell right that ends the episode when it reaches x >= 2.5: from x = 0.5 the rollout goes
    # through s_1 at 1.5 (no end) and ends at s_2 at 2.5, worth gamma^2 * G(s_2), whatever s_3 is worth
    model = make_model(horizon=3, actor_horizon=3, seed=0)
    model.imagination.action_values = lambda states, value_net: states[:, :1] / 10

    def imagine(obs, actions, noise=None, features=None):
        next_obs = obs + th.tensor([1.0, 0.0])
        return next_obs, (next_obs[:, :1] >= 2.5).float()

    model.predictor.imagine = imagine
    value = model.imagination.policy_value(th.tensor([[0.5, 0.5]]), th.zeros((1, 2)), model.value_net)
    assert value.item() == pytest.approx(model.gamma**2 * 0.25, rel=1e-5)


def test_policy_rollout_gradient_reaches_the_action_network_only_through_states():
    model = make_model(horizon=3, actor_horizon=3, n_action_samples=0, seed=0)
    model.learn(150)
    observations = th.as_tensor(model.replay_buffer.observations[:32, 0], device=model.device)
    model.policy.zero_grad()
    model._actor_loss(observations).backward()
    actor_grads = [param.grad for param in model.actor.parameters()]
    assert all(grad is not None for grad in actor_grads) and any(grad.abs().sum() > 0 for grad in actor_grads)
    # Ŵ's end probabilities are held fixed: A cannot gain by moving where an imagined episode ends
    assert all(param.grad is None or param.grad.abs().sum() == 0 for param in model.predictor.special_net.parameters())


@pytest.mark.parametrize("actor_horizon", [1, 3])
def test_actor_horizon_one_is_eq_4(actor_horizon):
    model = make_model(horizon=3, actor_horizon=actor_horizon, n_action_samples=0, seed=0)
    model.learn(150)
    observations = th.as_tensor(model.replay_buffer.observations[:32, 0], device=model.device)
    with th.no_grad():
        predicted_next = model.predictor(observations, model.actor(observations))
        one_step = -model.imagination.action_values(predicted_next, model.value_net).mean()
        loss = model._actor_loss(observations)
    # The residual draws are off (no residuals given), so eq. 4 is exactly -G(P(s, A(s)))
    assert (loss.item() == pytest.approx(one_step.item())) == (actor_horizon == 1)


def test_horizon_runs_and_is_deterministic():
    def train(seed):
        model = make_model(seed=seed, horizon=3, n_action_samples=4)
        model.learn(250)
        return model

    model = train(0)
    assert nested_equal(train(0).get_parameters(), model.get_parameters())
    assert all(th.isfinite(param).all() for param in model.predictor.special_net.parameters())
