"""Goal-conditioned RFPG: the relabelling buffer, the imagined targets with w from the predicted goal, and the API."""

import itertools

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium.wrappers import TimeLimit
from helpers import nested_equal, with_readings
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_rfpg import RFPG, GoalStateQuantityReplayBuffer, GoalStateQuantityWrapper, StateQuantityReplayBuffer
from sb3_rfpg_envs import GoalFrozenLakeEnv

# A 4x4 lake with a hole at (0.5, 3.5) and the fixed goal G at (3.5, 3.5)
DESC = ["SFFF", "FFFF", "FFFF", "HFFG"]
GOAL_LAKE = "ContinuousFrozenLakeGoal-v0"
TINY = dict(policy_kwargs=dict(net_arch=[16, 16]), learning_starts=200, batch_size=32)


def goal_env(**kwargs) -> DummyVecEnv:
    return DummyVecEnv([lambda: TimeLimit(GoalFrozenLakeEnv(desc=DESC, **kwargs), max_episode_steps=50)])


def observation(position, goal=(3.5, 3.5)) -> dict[str, np.ndarray]:
    position = np.array([position], dtype=np.float32)
    return {"observation": position, "achieved_goal": position.copy(), "desired_goal": np.array([goal], dtype=np.float32)}


def hand_built_buffer(**kwargs) -> GoalStateQuantityReplayBuffer:
    """
    Three stored episodes (positions are cell centres, the desired goal is G):

    - A (positions 0-3), cut by the time limit: (0.5, 0.5) -> (1.5, 0.5) -> (2.5, 0.5) -> (3.5, 0.5) -> (3.5, 1.5)
    - B (positions 4-5), into the hole: (1.5, 2.5) -> (0.5, 2.5) -> (0.5, 3.5)
    - C (positions 6-7), into G: (2.5, 2.5) -> (3.5, 2.5) -> (3.5, 3.5)
    """
    env = goal_env()
    buffer = GoalStateQuantityReplayBuffer(100, env.observation_space, env.action_space, env=env, device="cpu", **kwargs)
    episodes = [
        ([(0.5, 0.5), (1.5, 0.5), (2.5, 0.5), (3.5, 0.5), (3.5, 1.5)], 0, True),
        ([(1.5, 2.5), (0.5, 2.5), (0.5, 3.5)], -1, False),
        ([(2.5, 2.5), (3.5, 2.5), (3.5, 3.5)], 1, False),
    ]
    for positions, last_w, truncated in episodes:
        for step, (position, next_position) in enumerate(itertools.pairwise(positions)):
            last = step == len(positions) - 2
            info = {"state_quantity": last_w if last else 0, "TimeLimit.truncated": last and truncated}
            buffer.add(
                observation(position), observation(next_position), np.zeros((1, 2)), np.zeros(1), np.array([last]), [info]
            )
    return buffer


def relabel(buffer, batch_inds, goal_inds):
    batch_inds = np.asarray(batch_inds)
    return buffer._relabelled_samples(batch_inds, np.zeros_like(batch_inds), np.asarray(goal_inds))


def column(samples, name) -> list:
    return getattr(samples, name)[:, 0].tolist()


def test_buffer_records_episodes():
    buffer = hand_built_buffer()
    np.testing.assert_array_equal(buffer.ep_start[:8, 0], [0, 0, 0, 0, 4, 4, 6, 6])
    np.testing.assert_array_equal(buffer.ep_length[:8, 0], [4, 4, 4, 4, 2, 2, 2, 2])
    # The flat layout: observation, achieved goal, desired goal
    np.testing.assert_array_equal(buffer.observations[1, 0], [1.5, 0.5, 1.5, 0.5, 3.5, 3.5])


def test_relabelled_goal_and_w_under_future_goals():
    buffer = hand_built_buffer()
    # Episode A with the goal (3.5, 0.5), reached by the transition at position 2
    samples = relabel(buffer, [0, 1, 2, 3], [2, 2, 2, 2])
    assert samples.observations[:, 4:].tolist() == [[3.5, 0.5]] * 4
    assert samples.next_observations[:, 4:].tolist() == [[3.5, 0.5]] * 4
    assert column(samples, "state_quantities") == [0.0, 0.0, 1.0, 0.0]
    # Reaching the relabelled goal is special through w; no stored end is terminal here (the last is the time limit)
    assert column(samples, "dones") == [0.0, 0.0, 0.0, 0.0]
    # The segment under the new goal ends where it is reached; the step after it has no known outcome
    assert column(samples, "steps_to_outcome") == [3, 2, 1, -1]
    assert column(samples, "outcomes") == [1.0, 1.0, 1.0, 0.0]


def test_a_failure_stays_a_failure_under_every_goal():
    buffer = hand_built_buffer()
    # Episode B: the goal of its first step's end (0.5, 2.5), then the hole itself as the goal
    samples = relabel(buffer, [4, 5, 5], [4, 4, 5])
    assert column(samples, "state_quantities") == [1.0, -1.0, -1.0]
    assert column(samples, "dones") == [0.0, 1.0, 1.0]
    assert column(samples, "steps_to_outcome") == [1, 1, 1]
    assert column(samples, "outcomes") == [1.0, -1.0, -1.0]
    # Under a goal that the episode never reaches, the first step's segment ends in the hole
    samples = relabel(buffer, [4], [0])
    assert column(samples, "state_quantities") == [0.0] and column(samples, "steps_to_outcome") == [2]
    assert column(samples, "outcomes") == [-1.0]


def test_the_desired_goal_ends_nothing_under_another_goal():
    buffer = hand_built_buffer()
    # Episode C reached G, the desired goal; relabelled with (3.5, 2.5), its last step is an ordinary one
    samples = relabel(buffer, [6, 7], [6, 6])
    assert column(samples, "state_quantities") == [1.0, 0.0]
    assert column(samples, "dones") == [0.0, 0.0]
    assert column(samples, "steps_to_outcome") == [1, -1]
    # Relabelled with G itself, it is the stored transition
    samples = relabel(buffer, [6, 7], [7, 7])
    assert column(samples, "state_quantities") == [0.0, 1.0] and column(samples, "steps_to_outcome") == [2, 1]


@pytest.mark.parametrize(
    "strategy, expected",
    [
        # From the second step of episode A (positions 0-3)
        ("future", {1, 2, 3}),
        ("final", {3}),
        ("episode", {0, 1, 2, 3}),
    ],
)
def test_goal_selection_strategies(strategy, expected):
    buffer = hand_built_buffer(goal_selection_strategy=strategy)
    goal_inds = buffer._goal_indices(np.ones(200, dtype=np.int64), np.zeros(200, dtype=np.int64))
    assert set(goal_inds.tolist()) == expected


def test_sample_relabels_its_share_and_targets_reach_their_goal():
    buffer = hand_built_buffer(n_sampled_goal=4)
    samples = buffer.sample(50)
    assert samples.observations.shape == (50, 6)
    # 40 relabelled with an achieved goal of the episode, 10 with the desired goal G
    relabelled_goals = samples.observations[:40, 4:]
    assert not th.all(relabelled_goals == th.tensor([3.5, 3.5]))
    assert th.all(samples.observations[40:, 4:] == th.tensor([3.5, 3.5]))
    targets = buffer.sample_targets(20)
    assert targets is not None and th.all(targets.state_quantities == 1.0)
    # The transition into the hole is never one
    assert not th.any((targets.next_observations[:, :2] == th.tensor([0.5, 3.5])).all(dim=1))


def test_no_relabelling():
    buffer = hand_built_buffer(n_sampled_goal=0)
    samples = buffer.sample(50)
    assert th.all(samples.observations[:, 4:] == th.tensor([3.5, 3.5]))
    # The stored target transitions alone: the one into G
    targets = buffer.sample_targets(5)
    assert targets is not None and th.all(targets.next_observations[:, :2] == th.tensor([3.5, 3.5]))


def add_step(buffer, done: bool) -> None:
    info = {"state_quantity": 0}
    buffer.add(observation((0.5, 0.5)), observation((1.5, 0.5)), np.zeros((1, 2)), np.zeros(1), np.array([done]), [info])


def test_running_episodes_are_not_sampled():
    env = goal_env()
    buffer = GoalStateQuantityReplayBuffer(10, env.observation_space, env.action_space, env=env, device="cpu")
    add_step(buffer, done=False)
    with pytest.raises(RuntimeError, match="learning_starts"):
        buffer.sample(4)


def test_overwritten_episodes_are_removed_whole():
    env = goal_env()
    buffer = GoalStateQuantityReplayBuffer(3, env.observation_space, env.action_space, env=env, device="cpu")
    for done in (False, True, False, False):
        add_step(buffer, done)
    # The first episode (positions 0 and 1) lost position 0 to the new episode, which still runs: nothing is complete
    np.testing.assert_array_equal(buffer.ep_length[:, 0], [0, 0, 0])


def test_buffer_knows_whether_a_complete_episode_is_stored():
    env = goal_env()
    buffer = GoalStateQuantityReplayBuffer(3, env.observation_space, env.action_space, env=env, device="cpu")
    assert not buffer.has_complete_episode
    add_step(buffer, done=False)
    assert not buffer.has_complete_episode
    add_step(buffer, done=True)
    assert buffer.has_complete_episode
    # The new episode overwrites the first position of the complete one, which goes whole
    add_step(buffer, done=False)
    add_step(buffer, done=False)
    assert not buffer.has_complete_episode


def test_goal_model_trains_once_an_episode_is_complete(tmp_path):
    # Episodes of 50 steps, longer than learning_starts: no gradient step, and no error, before the first one ends
    model = RFPG("MultiInputPolicy", goal_env(start="random"), seed=0, **{**TINY, "learning_starts": 10})
    model.learn(30)
    assert model._n_updates == 0
    model.learn(120, reset_num_timesteps=False)
    assert model._n_updates > 0
    # Loaded without its replay buffer, a model goes on learning, from the first episode of its new buffer
    model.save(tmp_path / "goal")
    loaded = RFPG.load(tmp_path / "goal", env=goal_env(start="random"))
    loaded.learn(30, reset_num_timesteps=False)
    assert loaded._n_updates == model._n_updates
    loaded.learn(120, reset_num_timesteps=False)
    assert loaded._n_updates > model._n_updates


def hand_set_goal_model(imagined_goal_w: bool) -> RFPG:
    """RFPG on the goal lake whose P moves the position one cell right per step and never predicts an end."""
    algorithm = with_readings(imagined_goal_w=imagined_goal_w)
    model = algorithm("MultiInputPolicy", goal_env(), horizon=5, gamma=0.5, target_policy_noise=0.0, **TINY)
    with th.no_grad():
        # Half-widths of 2 cells: 0.5 is one cell, on the observation and the achieved goal
        model.predictor.delta_net[-1].weight.zero_()
        model.predictor.delta_net[-1].bias.copy_(th.tensor([0.5, 0.0, 0.5, 0.0, 0.5, 0.0]))
        model.predictor.special_net[-1].weight.zero_()
        model.predictor.special_net[-1].bias.fill_(-30.0)
    return model


def test_imagined_target_stops_where_the_predicted_goal_is_reached():
    # From (0.5, 0.5) with the goal two cells right, (2.5, 0.5): the second imagined step reaches it, gamma^2 * 1
    model = hand_set_goal_model(imagined_goal_w=True)
    observations = th.tensor([[0.5, 0.5, 0.5, 0.5, 2.5, 0.5]])
    with th.no_grad():
        states = model.imagination.rollout(observations).states
        # P leaves the desired goal as it is
        assert th.all(states[..., 4:] == th.tensor([2.5, 0.5]))
        assert model.imagination.value_targets(observations).item() == pytest.approx(0.25)
        # Into the hole at (0.5, 3.5), three cells down: not seen by the goals (the hole is a failure of the observation),
        # so the target is G's bootstrap, not -1 * gamma^3
        assert model.imagination.value_targets(th.tensor([[3.5, 3.5, 3.5, 3.5, 2.5, 0.5]])).item() != pytest.approx(-0.125)


def test_imagined_target_without_goal_w_reads_g():
    model = hand_set_goal_model(imagined_goal_w=False)
    with th.no_grad():
        target = model.imagination.value_targets(th.tensor([[0.5, 0.5, 0.5, 0.5, 2.5, 0.5]])).item()
    # G is untrained, so its values are far from the reached goal's 1
    assert target != pytest.approx(0.25, abs=0.05)


def test_goal_model_learns_saves_and_loads(tmp_path):
    env = goal_env(goal="random", start="random")
    model = RFPG("MultiInputPolicy", env, seed=0, **TINY)
    assert isinstance(model.replay_buffer, GoalStateQuantityReplayBuffer)
    model.learn(400)
    assert model._outcome_known
    observations = env.reset()
    actions = model.predict(observations, deterministic=True)[0]
    model.save(tmp_path / "goal")
    model.save_replay_buffer(tmp_path / "buffer")
    loaded = RFPG.load(tmp_path / "goal", env=goal_env(goal="random", start="random"))
    np.testing.assert_array_equal(loaded.predict(observations, deterministic=True)[0], actions)
    loaded.load_replay_buffer(tmp_path / "buffer")
    assert loaded.replay_buffer.size() == model.replay_buffer.size()
    loaded.learn(100, reset_num_timesteps=False)
    # A model loaded without an env still predicts, without waypoints, which read the env's w
    with pytest.warns(UserWarning, match="has no env"):
        without_env = RFPG.load(tmp_path / "goal")
    waypoints, model.policy.goal_planner = model.policy.goal_planner, None
    direct = model.predict(observations, deterministic=True)[0]
    np.testing.assert_array_equal(without_env.predict(observations, deterministic=True)[0], direct)
    model.policy.goal_planner = waypoints


def test_goal_model_with_several_envs_and_vec_normalize():
    env = VecNormalize(make_vec_env(GOAL_LAKE, n_envs=2, seed=0, env_kwargs=dict(goal="random")), norm_reward=False)
    model = RFPG("MultiInputPolicy", env, seed=0, **TINY)
    model.learn(400)
    samples = model.replay_buffer.sample(8, env=env)
    # The buffer keeps the env's own units and samples normalised observations
    assert model.replay_buffer.observations.max() > 1.0
    assert th.all(samples.observations.abs() <= env.clip_obs)


class NaNReward(gym.Wrapper):
    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, float("nan"), terminated, truncated, info


def test_goal_model_is_reward_free():
    def trained(wrap: bool):
        def make():
            env = TimeLimit(GoalFrozenLakeEnv(desc=DESC, goal="random"), max_episode_steps=50)
            return NaNReward(env) if wrap else env

        model = RFPG("MultiInputPolicy", DummyVecEnv([make]), seed=0, **TINY)
        return model.learn(300).get_parameters()

    assert nested_equal(trained(True), trained(False))


def test_goal_env_needs_its_buffer():
    with pytest.raises(ValueError, match="GoalStateQuantityReplayBuffer"):
        RFPG("MultiInputPolicy", goal_env(), replay_buffer_class=StateQuantityReplayBuffer)
    with pytest.raises(NotImplementedError, match="FlattenObservation"):
        RFPG("MultiInputPolicy", DictEnv())


class DictEnv(gym.Env):
    """A Dict observation that is not a goal env's."""

    observation_space = gym.spaces.Dict({"position": gym.spaces.Box(0, 1, (2,))})
    action_space = gym.spaces.Box(-1, 1, (2,))


def test_goal_env_without_state_quantity_says_what_to_do():
    class Fetchlike(gym.Env):
        observation_space = GoalFrozenLakeEnv(desc=DESC).observation_space
        action_space = gym.spaces.Box(-1, 1, (2,))

        def compute_reward(self, achieved_goal, desired_goal, info):
            return -(np.linalg.norm(achieved_goal - desired_goal, axis=-1) > 0.05).astype(np.float32)

    with pytest.raises(ValueError, match=r"compute_reward does not say.*GoalStateQuantityWrapper"):
        RFPG("MultiInputPolicy", Fetchlike())


def test_goal_wrapper():
    env = GoalFrozenLakeEnv(desc=DESC)
    wrapped = GoalStateQuantityWrapper(env, distance_threshold=0.5, is_failure=lambda obs: bool(obs[1] > 3.0))
    goals = np.array([[1.0, 1.0], [1.0, 1.4], [1.0, 1.6]])
    np.testing.assert_array_equal(wrapped.compute_state_quantity(goals, np.array([1.0, 1.0]), None), [1.0, 1.0, 0.0])
    wrapped.reset(seed=0)
    _, _, _, _, info = wrapped.step(np.zeros(2, dtype=np.float32))
    assert info["state_quantity"] == 0
    with pytest.raises(ValueError, match="distance_threshold"):
        GoalStateQuantityWrapper(env)
    with pytest.raises(ValueError, match="StateQuantityWrapper"):
        GoalStateQuantityWrapper(gym.make("CartPole-v1"))


@pytest.mark.parametrize("predict_with_target", [None, False])
def test_goal_model_deploys_a_target_by_default(predict_with_target, capsys):
    # On a goal task the default deploys A-target from the first step on, relabelled targets or not, and says so once
    env = goal_env(goal="random", start="random")
    model = RFPG("MultiInputPolicy", env, seed=0, predict_with_target=predict_with_target, verbose=1, **TINY)
    assert model.policy.predict_with_target == (predict_with_target is None)
    model.learn(300)
    assert model._target_known
    assert model.policy.predict_with_target == (predict_with_target is None)
    out = capsys.readouterr().out
    assert out.count("deterministic actions come from A-target") == (predict_with_target is None)
    assert "deterministic actions come from A now" not in out
    # Without the plan, whose waypoints both actors would be given alike
    model.policy.goal_planner = None
    observations = env.reset()
    deployed = model.actor_target if predict_with_target is None else model.actor
    with th.no_grad():
        expected = deployed(model.policy.goal_layout.flatten(model.policy.obs_to_tensor(observations)[0])).numpy()
    actions = model.predict(observations, deterministic=True)[0]
    np.testing.assert_allclose(actions, model.policy.unscale_action(expected), atol=1e-5)
