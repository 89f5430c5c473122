import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env

import sb3_rfpg_envs  # noqa: F401
from sb3_rfpg_envs import ContinuousFrozenLakeEnv

ENV_IDS = ["ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"]
OPTIONS = [
    {},
    {"start": "random"},
    {"reward": "shaped"},
    {"reward": "shaped", "reward_weights": (1.0, 0.5), "reward_norm": 1.0},
    {"reward": "goal_distance"},
    {"reward": "potential"},
    {"slip_prob": 0.0},
    {"speed": 1.0},
]


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("kwargs", OPTIONS)
def test_check_env(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped)
    gym_check_env(env.unwrapped, skip_render_check=True)


def test_random_map_and_custom_desc():
    env = ContinuousFrozenLakeEnv(map_name=None, size=5, p=0.8, map_seed=3)
    assert env.desc.shape == (5, 5)
    check_env(env)
    env = ContinuousFrozenLakeEnv(desc=["SF", "HG"])
    check_env(env)


def rollout(env, seed, n_steps=50):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trajectory = [obs]
    for _ in range(n_steps):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        trajectory.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    return np.array(trajectory)


def test_seeded_rollouts_are_reproducible():
    env = gym.make("ContinuousFrozenLake-v0", start="random")
    np.testing.assert_array_equal(rollout(env, 42), rollout(env, 42))
    assert not np.array_equal(rollout(env, 42), rollout(env, 43))


def test_slip_rate():
    slip_prob, n_steps = 0.1, 20_000
    # A lake with no hole, so no episode ends early
    env = ContinuousFrozenLakeEnv(desc=["SFFF", "FFFF", "FFFF", "FFFG"], slip_prob=slip_prob)
    env.reset(seed=0)
    slips = 0
    for _ in range(n_steps):
        env.position = np.array([1.5, 1.5])
        _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        slips += info["slipped"]
        # Without a slip the agent moves exactly `speed` to the right
        if not info["slipped"]:
            np.testing.assert_allclose(env.position, [1.8, 1.5])
        else:
            np.testing.assert_allclose(np.linalg.norm(env.position - [1.5, 1.5]), 0.3)
    # 6 standard deviations: a wrong rate (e.g. 0.05 or 0.15) fails, the right one passes by chance with p < 1e-8
    std = np.sqrt(slip_prob * (1 - slip_prob) / n_steps)
    assert abs(slips / n_steps - slip_prob) < 6 * std


def test_holes_and_goal_terminate_with_state_quantity():
    env = ContinuousFrozenLakeEnv(map_name="4x4", slip_prob=0.0, speed=1.0)
    env.reset(seed=0)
    # S at (0.5, 0.5), hole at row 1, col 1
    env.position = np.array([1.5, 0.5])
    _, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert terminated and not truncated
    assert info["state_quantity"] == -1 and reward == -1 and not info["is_success"]
    env.reset()
    env.position = np.array([2.5, 3.5])
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and info["state_quantity"] == 1 and reward == 1 and info["is_success"]
    env.reset()
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not terminated and info["state_quantity"] == 0 and reward == 0 and not info["is_success"]


def test_vectorised_state_quantity():
    env = ContinuousFrozenLakeEnv(map_name="4x4")
    positions = np.array([[[0.5, 0.5], [1.5, 1.5]], [[3.9, 3.9], [4.0, 4.0]]])
    np.testing.assert_array_equal(env.state_quantity(positions), [[0, -1], [1, 1]])
    with pytest.raises(ValueError, match="shape"):
        env.state_quantity(np.zeros(3))


def test_walls_clip():
    env = ContinuousFrozenLakeEnv(map_name="4x4", slip_prob=0.0)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(np.array([-1.0, -1.0], dtype=np.float32))
    np.testing.assert_array_equal(obs, [0.0, 0.0])
    assert env.observation_space.contains(obs)


def test_truncation_is_not_termination():
    env = gym.make("ContinuousFrozenLake-v0", slip_prob=0.0, max_episode_steps=10)
    env.reset(seed=0)
    for _ in range(10):
        _, _, terminated, truncated, _ = env.step(np.array([-1.0, -1.0], dtype=np.float32))
    assert truncated and not terminated


def test_shaped_reward_is_eq1():
    env = ContinuousFrozenLakeEnv(map_name="4x4", reward="shaped", reward_weights=(1.0, 1.0), reward_norm=1.0, slip_prob=0.0)
    env.reset(seed=0)
    _, reward, _, _, _ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    # From (0.8, 0.5) to the goal centre (3.5, 3.5): L1 distance 2.7 + 3.0
    assert reward == pytest.approx(-5.7)


@pytest.mark.parametrize("terminal_weight", [10.0, 3.0])
def test_goal_distance_reward(terminal_weight):
    env = ContinuousFrozenLakeEnv(map_name="4x4", reward="goal_distance", terminal_weight=terminal_weight, slip_prob=0.0)
    env.reset(seed=0)
    _, reward, _, _, _ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    # From (0.8, 0.5) to the goal centre (3.5, 3.5): Euclidean distance sqrt(2.7^2 + 3^2), divided by n = 4
    assert reward == pytest.approx(-np.hypot(2.7, 3.0) / 4)
    env.unwrapped.position = np.array([2.9, 3.5])
    _, reward, terminated, _, _ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and reward == pytest.approx(terminal_weight - 0.3 / 4)
    env.reset(seed=0)
    env.unwrapped.position = np.array([1.5, 0.9])
    _, reward, terminated, _, _ = env.step(np.array([0.0, 1.0], dtype=np.float32))  # into the hole at row 1, col 1
    assert terminated and reward == pytest.approx(-terminal_weight - np.hypot(2.0, 2.3) / 4)


def test_potential_is_minus_the_geodesic_distance():
    # No hole: the straight line from the start's centre to the goal cell's corner, sqrt(0.5^2 + 0.5^2), over n = 2
    env = ContinuousFrozenLakeEnv(desc=["SF", "FG"], reward="potential")
    assert env.potential(np.array([0.5, 0.5])) == pytest.approx(-np.sqrt(0.5) / 2)
    # D is measured between sub-cell centres (8 per cell): 0.05 cells from the goal is one sub-cell step, 1 / 8
    assert env.potential(np.array([[1.5, 1.5], [1.5, 0.95]])) == pytest.approx([0.0, -0.125 / 2], abs=1e-9)
    # A wall of holes between the start and the goal: the way round, by the wall's corner (2, 1) and the corner (2, 2)
    # to the goal cell's corner (1, 2), is 1.51 + 1 + 1 cells from the first sub-cell's centre (0.5625, 0.5625); paths
    # on an 8-connected grid of sub-cell centres are up to 8 % longer than straight ones, and each corner is rounded to
    # the nearest sub-cell centre outside the holes. Inside a hole Phi is 0
    env = ContinuousFrozenLakeEnv(desc=["SFF", "HHF", "GFF"], reward="potential")
    straight = np.hypot(2 - 0.5625, 1 - 0.5625) + 2.0
    assert straight <= -env.potential(np.array([0.5, 0.5])) * 3 <= 1.15 * straight
    assert env.potential(np.array([0.5, 1.5])) == 0.0
    # A frozen cell walled off from the goal
    env = ContinuousFrozenLakeEnv(desc=["SH", "HG"], reward="potential")
    assert env.potential(np.array([0.5, 0.5])) == -2.0


@pytest.mark.parametrize("potential_gamma", [0.99, 0.9])
def test_potential_shaping_telescopes(potential_gamma):
    # Along any trajectory, sum_t g^t (r_t - c w_t) = g^T Phi(s_T) - Phi(s_0), with Phi(s_T) = 0 where it ends
    env = gym.make("ContinuousFrozenLake8x8-v0", reward="potential", potential_gamma=potential_gamma, start="random")
    lake = env.unwrapped
    env.action_space.seed(0)
    ended = 0
    for episode in range(10):
        obs, _ = env.reset(seed=episode)
        phi_0, shaping, t, done = lake.potential(obs.astype(np.float64)), 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            shaping += potential_gamma**t * (reward - lake.terminal_weight * info["state_quantity"])
            t, done = t + 1, terminated or truncated
        ended += terminated
        assert shaping == pytest.approx(potential_gamma**t * lake.potential(lake.position) - phi_0, abs=1e-9)
    assert ended > 0
    with pytest.raises(ValueError, match="potential_gamma"):
        ContinuousFrozenLakeEnv(reward="potential", potential_gamma=0.0)


def test_random_start_is_on_frozen_cells():
    env = ContinuousFrozenLakeEnv(map_name="8x8", start="random")
    starts = np.array([env.reset(seed=seed)[0] for seed in range(300)])
    assert np.all(env.state_quantity(starts) == 0)
    assert len(np.unique(np.floor(starts), axis=0)) > 20
    obs, _ = env.reset(options={"start": "fixed"})
    np.testing.assert_array_equal(obs, [0.5, 0.5])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"map_name": "5x5"}, "Unknown map_name"),
        ({"slip_prob": 1.5}, "slip_prob"),
        ({"slip_prob": -0.1}, "slip_prob"),
        ({"desc": ["FFF", "FHF", "FFG"]}, "exactly one S"),
        ({"desc": ["SFF", "FHF", "FFF"]}, "exactly one G"),
        ({"desc": ["SFX", "FHF", "FFG"]}, "letters"),
        ({"desc": ["SFF", "FFG"]}, "square"),
        ({"speed": 0.0}, "speed"),
        ({"start": "middle"}, "start"),
        ({"reward": "dense"}, "reward"),
        ({"reward_weights": (1.0,)}, "reward_weights"),
        ({"terminal_weight": 0.0}, "terminal_weight"),
    ],
)
def test_invalid_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ContinuousFrozenLakeEnv(**kwargs)


@pytest.mark.parametrize("action, match", [([np.nan, 0.0], "finite"), ([np.inf, 0.0], "finite"), ([1.0, 0.0, 0.0], "shape")])
def test_invalid_action(action, match):
    env = ContinuousFrozenLakeEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(np.array(action, dtype=np.float32))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_array_render(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    n = env.unwrapped.n
    assert frame.shape == (48 * n, 48 * n, 3) and frame.dtype == np.uint8
    # The agent is drawn in the start cell
    assert (frame[:48, :48] == [220, 40, 40]).all(axis=-1).any()


def test_registered_specs():
    for env_id, steps in zip(ENV_IDS, (100, 200), strict=True):
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == steps and spec.reward_threshold is not None


def test_sparse_reward_is_w():
    # The baselines' sparse reward r = w: +1 at the goal, -1 in a hole, 0 elsewhere, on every step of random episodes
    env = gym.make("ContinuousFrozenLake-v0", start="random")
    env.action_space.seed(0)
    env.reset(seed=0)
    outcomes = set()
    for _ in range(2_000):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert reward == info["state_quantity"]
        outcomes.add(info["state_quantity"])
        if terminated or truncated:
            env.reset()
    assert outcomes == {-1.0, 0.0, 1.0}
