import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import ENV_ID, TINY, nested_equal
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_rfpg import RFPG
from sb3_rfpg.episodes import time_limit
from sb3_rfpg.waypoints import (
    RECENT_EPISODES,
    TRAINING_GRAPH_EVERY,
    WaypointGraph,
    shortest_paths,
    steps_from_values,
)
from sb3_rfpg_envs import GoalFrozenLakeEnv

INF = math.inf


def test_steps_from_values():
    values = th.tensor([0.9**3, 1.0, 0.9**0.5, 0.0, -0.5])
    steps = steps_from_values(values, gamma=0.9)
    assert steps[:3].tolist() == pytest.approx([3.0, 0.0, 0.5], abs=1e-5)
    assert th.isinf(steps[3:]).all()
    # Under gamma = 0 only a goal reached has a known distance
    assert steps_from_values(values, gamma=0.0).tolist() == [math.inf, 0.0, math.inf, math.inf, math.inf]


def line_graph(blocked: th.Tensor | None = None) -> WaypointGraph:
    """Four nodes on a line, 5 steps apart, and a fifth beside the middle, 6 steps from nodes 1 and 2; edges up to 6."""
    positions = th.tensor([0.0, 5.0, 10.0, 15.0])
    lengths = th.full((5, 5), 100.0)
    lengths[:4, :4] = (positions.unsqueeze(0) - positions.unsqueeze(1)).abs()
    lengths[4, 1] = lengths[1, 4] = lengths[4, 2] = lengths[2, 4] = 6.0
    return WaypointGraph(lengths, max_edge=6.0, blocked=blocked)


def test_shortest_paths_through_the_graph():
    graph = line_graph()
    # The edge from 0 to 2 (10 steps) is longer than max_edge: cut, and the path goes through node 1
    assert math.isinf(graph.edges[0, 2]) and graph.edges[0, 1] == 5.0
    assert graph.path(0, 3) == [0, 1, 2, 3] and graph.distances[0, 3] == 15.0
    assert graph.path(3, 0) == [3, 2, 1, 0]
    assert graph.path(2, 2) == [2]


def test_a_blocked_edge_is_removed():
    blocked = th.zeros((5, 5), dtype=th.bool)
    blocked[1, 2] = blocked[2, 1] = True
    graph = line_graph(blocked)
    # The edge that crosses a failure is gone: the path goes round it through node 4
    assert math.isinf(graph.edges[1, 2])
    assert graph.path(0, 3) == [0, 1, 4, 2, 3] and graph.distances[0, 3] == 22.0


def test_unreachable_nodes():
    distances, next_hops = shortest_paths(th.tensor([[0.0, 1.0], [INF, 0.0]]))
    assert distances[1, 0] == INF and next_hops[1, 0] == -1 and next_hops[0, 1] == 1
    graph = WaypointGraph(th.tensor([[0.0, 1.0], [INF, 0.0]]), max_edge=2.0)
    assert graph.path(1, 0) == []


def test_next_waypoint():
    graph = line_graph()
    # A state 2 steps from node 0 and 3 from node 1; goals 1 step beyond node 3 (far), and 4 steps from the state
    to_nodes = th.tensor([[2.0, 3.0, 8.0, 13.0, 9.0]] * 2)
    from_nodes = th.tensor([[16.0, 11.0, 6.0, 1.0, 12.0], [2.0, 3.0, 8.0, 13.0, 9.0]])
    waypoints = graph.next_waypoints(to_nodes, from_nodes, direct=th.tensor([INF, 4.0]), min_distance=6.0)
    # Far: through node 1, 3 + 10 + 1 = 14 steps (through node 0 it is 2 + 15 + 1); near: the goal itself
    assert waypoints.nodes.tolist() == [1, -1]
    assert waypoints.path_lengths.tolist() == [14.0, 4.0]
    # Node 2 of the path is within reach too (5 steps): the waypoint is the node nearest the path's end that is
    to_nodes[0, 2] = 5.0
    assert graph.next_waypoints(to_nodes, from_nodes, th.tensor([INF, 4.0]), min_distance=6.0).nodes.tolist() == [2, -1]
    # ... unless the state's hop to it is longer than max_hop: node 1 at 3 steps, and at a hop of 2 only node 0
    for max_hop, node in ((4.0, 1), (2.0, 0)):
        waypoints = graph.next_waypoints(to_nodes, from_nodes, th.tensor([INF, 4.0]), min_distance=6.0, max_hop=max_hop)
        assert waypoints.nodes.tolist() == [node, -1]
    assert waypoints.path_lengths[0] == 2.0 + 15.0 + 1.0
    # A goal closer than min_distance is taken directly, though the graph knows a path
    assert graph.next_waypoints(to_nodes, from_nodes, th.tensor([20.0, 4.0]), min_distance=30.0).nodes.tolist() == [-1, -1]


def test_a_reached_waypoint_is_passed():
    graph = line_graph()
    # The far goal of test_next_waypoint, whose waypoint is node 1 (node 2 is out of reach), on the path 1, 2, 3
    to_nodes = th.tensor([[2.0, 3.0, 8.0, 13.0, 9.0]])
    from_nodes = th.tensor([[16.0, 11.0, 7.0, 1.0, 12.0]])

    def waypoint(*reached_nodes: int) -> int:
        reached = th.zeros((1, 5), dtype=th.bool)
        reached[0, list(reached_nodes)] = True
        return int(graph.next_waypoints(to_nodes, from_nodes, th.tensor([INF]), 6.0, reached).nodes)

    # Where the state achieves node 1's goal already (as in node 1's cell of a lake), the plan heads for node 2 beyond
    # it, and further on past every node reached; with the path's last node reached, for the goal itself
    assert waypoint() == 1 and waypoint(0) == 1
    assert waypoint(1) == 2 and waypoint(1, 2) == 3
    assert waypoint(1, 2, 3) == -1


def test_no_waypoint_where_the_graph_is_no_shorter():
    graph = line_graph()
    to_nodes = th.tensor([[2.0, 3.0, 8.0, 13.0, 9.0]])
    from_nodes = th.tensor([[16.0, 11.0, 6.0, 1.0, 12.0]])
    # G reads the far goal as 12 steps away, shorter than the 14 through the graph; and no node within reach
    assert graph.next_waypoints(to_nodes, from_nodes, th.tensor([12.0]), min_distance=6.0).nodes.tolist() == [-1]
    waypoints = graph.next_waypoints(to_nodes + 10.0, from_nodes, th.tensor([INF]), min_distance=6.0)
    assert waypoints.nodes.tolist() == [-1] and math.isinf(waypoints.path_lengths.item())


def goal_lake_env(**kwargs) -> gym.Env:
    return gym.make("ContinuousFrozenLakeGoal-v0", goal="random", start="random", **kwargs)


def goal_lake(**kwargs) -> DummyVecEnv:
    return DummyVecEnv([lambda: goal_lake_env(**kwargs)])


def test_the_reach_of_a_plan_is_a_share_of_the_time_limit():
    assert time_limit(goal_lake()) == 100
    # 200 steps per episode on the 8x8 goal lake: goals beyond 13 steps are planned for, through edges of up to 13,
    # towards a waypoint at most 10 steps away (a thirtieth of the time limit is less); on the 4x4 goal lake's 100 steps
    # the longest edge, 7 steps, bounds the waypoint too
    lake8 = DummyVecEnv([lambda: gym.make("ContinuousFrozenLakeGoal8x8-v0", goal="random")])
    planner = RFPG("MultiInputPolicy", lake8, waypoints=True).planner
    assert (planner.min_distance, planner.max_edge, planner.max_hop) == pytest.approx((13.33, 13.33, 10.0), abs=0.01)
    planner = RFPG("MultiInputPolicy", goal_lake(), waypoints=True).planner
    assert planner.max_hop == planner.max_edge == pytest.approx(100 / 15)
    # An env with no registered time limit: PointMaze Medium's 600 steps, 40, 40 and 20
    assert time_limit(DummyVecEnv([lambda: GoalFrozenLakeEnv(goal="random")])) is None
    planner = RFPG("MultiInputPolicy", DummyVecEnv([lambda: GoalFrozenLakeEnv(goal="random")]), waypoints=True).planner
    assert (planner.min_distance, planner.max_edge, planner.max_hop) == pytest.approx((40.0, 40.0, 20.0))


def test_waypoints_need_a_goal_task():
    with pytest.raises(ValueError, match="waypoints=True plans towards goals"):
        RFPG("MlpPolicy", ENV_ID, waypoints=True)


def line_planner(read_rows: list[int] | None = None, learn_steps: int = 0):
    """
    A planner over nodes one unit apart on a line, x = 0 ... 10, with a hand-set G: 10 steps per unit of distance up to
    6 units, unknown (200 steps) beyond; ``read_rows`` collects how many rows each call of G reads. ``learn_steps``:
    the model's training before, of which only the planner's count of updates is left.
    """
    model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=True, **TINY)
    model.learn(learn_steps)
    planner = model.planner
    layout = model.policy.goal_layout
    # Thresholds set by hand: goals beyond 60 steps are planned for, through edges and to waypoints of up to 40 steps
    planner.min_distance, planner.max_edge, planner.max_hop = 60.0, 40.0, 40.0

    def steps(observations):
        if read_rows is not None:
            read_rows.append(len(observations))
        distance = (observations[:, layout.achieved] - observations[:, layout.desired]).norm(dim=1)
        return th.where(distance <= 6.0, 10 * distance, th.full_like(distance, 200.0))

    planner.steps = steps
    # An observation [x, 0], achieved goal [x, 0], any desired goal
    line = th.arange(11.0)
    planner.set_nodes(th.stack([line, 0 * line, line, 0 * line, 0 * line, 0 * line], dim=1))
    assert len(planner.nodes) == 11
    return model, planner, layout


def test_far_goals_are_retargeted_to_a_waypoint():
    _, planner, layout = line_planner()
    # From x = 0: a goal at x = 10 is too far for G (200 steps) and 100 steps through the graph; one at x = 3 is near
    observations = th.tensor([[0.0, 0.0, 0.0, 0.0, 10.0, 0.0], [0.0, 0.0, 0.0, 0.0, 3.0, 0.0]])
    retargeted = planner.retarget(observations)
    waypoint = retargeted[0, layout.desired]
    assert waypoint[1] == 0.0 and 0.0 < waypoint[0] <= 6.0
    assert th.equal(retargeted[1], observations[1]) and th.equal(retargeted[0, :4], observations[0, :4])
    # The actions of training head for the waypoint too, as RFPG's planner plans them, unless it plans evaluations only
    assert planner.in_training and th.equal(planner.retarget(observations, deterministic=False), retargeted)
    planner.in_training = False
    assert th.equal(planner.retarget(observations, deterministic=False), observations)


def test_the_distances_to_an_episode_goal_are_read_once():
    read_rows = []
    # After the first updates, so that the next one keeps the nodes
    model, planner, layout = line_planner(read_rows, learn_steps=200)
    observations = th.tensor([[0.0, 0.0, 0.0, 0.0, 10.0, 0.0]])
    planner.retarget(observations)
    # The graph's 121 pairs; the state, the state towards each of the 11 nodes, each node towards the goal
    assert read_rows == [121, 1, 11, 11]
    # Later in the episode: the same goal from another state, and the same plan as from scratch
    read_rows.clear()
    moved = observations.clone()
    moved[0, :4] = th.tensor([1.0, 0.0, 1.0, 0.0])
    retargeted = planner.retarget(moved)
    assert read_rows == [1, 11]
    # A new goal, and G changed, read the nodes' distances again
    read_rows.clear()
    other_goal = moved.clone()
    other_goal[0, layout.desired] = th.tensor([9.0, 0.0])
    planner.retarget(other_goal)
    assert read_rows == [1, 11, 11]
    read_rows.clear()
    planner.update(model.replay_buffer)
    assert th.equal(planner.retarget(moved), retargeted)
    assert read_rows == [121, 1, 11, 11]


def test_near_goals_read_only_their_own_distance():
    read_rows = []
    _, planner, _ = line_planner(read_rows)
    planner.current_graph()
    read_rows.clear()
    # Goals 30 and 50 steps away, within the 60 beyond which a goal is planned for
    observations = th.tensor([[0.0, 0.0, 0.0, 0.0, 3.0, 0.0], [2.0, 0.0, 2.0, 0.0, 7.0, 0.0]])
    retargeted = planner.retarget(observations)
    assert read_rows == [2]
    assert th.equal(retargeted, observations) and retargeted is not observations


def test_the_training_graph_is_built_again_every_so_often():
    model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=True, **TINY)
    model.learn(200)
    planner = model.planner
    graph = planner.training_graph()
    # G changes at every update: a deterministic plan builds a new graph, the actions of training keep theirs
    model.train(gradient_steps=1, batch_size=32)
    assert planner.current_graph() is not graph and planner.training_graph() is graph
    for _ in range(TRAINING_GRAPH_EVERY - 1):
        planner.update(model.replay_buffer)
    assert planner.training_graph() is not graph and planner.training_graph() is planner.current_graph()


def test_the_nodes_come_from_the_most_recent_states():
    model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=True, **TINY)
    model.learn(400)
    planner, buffer = model.planner, model.replay_buffer
    # A 3-step time limit: the last RECENT_EPISODES * 3 stored states, newest first
    planner.episode_steps = 3
    recent = buffer.observations[buffer.pos - RECENT_EPISODES * 3 : buffer.pos, 0]
    np.testing.assert_array_equal(planner.recent_states(buffer).numpy(), recent[::-1])
    # Older states, moved far away, are no nodes
    buffer.observations[: buffer.pos - RECENT_EPISODES * 3] = 99.0
    planner._n_updates = 0
    planner.update(buffer)
    nodes = planner.nodes.numpy()
    assert len(nodes) > 1 and all((node == recent).all(axis=1).any() for node in nodes)


class TowardsTheGoal(th.nn.Module):
    """A hand-set A: full speed from the achieved goal straight towards the desired goal."""

    def __init__(self, layout):
        super().__init__()
        self.layout = layout

    def forward(self, observations):
        direction = observations[:, self.layout.desired] - observations[:, self.layout.achieved]
        return direction / direction.norm(dim=1, keepdim=True).clamp(min=1e-6)


class Moves(th.nn.Module):
    """A hand-set P: the position (the observation and the achieved goal) moves 0.3 cells along the action."""

    def __init__(self, layout):
        super().__init__()
        self.layout = layout

    def forward(self, observations, actions):
        moved = observations.clone()
        for part in (self.layout.achieved, self.layout.slices["observation"]):
            moved[:, part] += 0.3 * actions
        return moved


def test_an_edge_whose_rollout_meets_a_hole_is_removed():
    model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=True)
    layout = model.policy.goal_layout
    model.policy.actor, model.policy.predictor = TowardsTheGoal(layout), Moves(layout)
    planner = model.planner
    planner.max_edge = 10.0
    # Cell centres (x, y) of the 4x4 map: the straight way from 0 to 1 crosses the hole at (1.5, 1.5); row 0 is frozen
    positions = th.tensor([[0.5, 1.5], [2.5, 1.5], [0.5, 0.5], [2.5, 0.5]])
    states = th.zeros((4, layout.flat_space.shape[0]))
    states[:, layout.achieved] = states[:, layout.slices["observation"]] = positions
    planner.set_nodes(states)
    n = len(planner.nodes)
    assert n == 4
    goals = planner.nodes[:, layout.achieved]
    pairs = planner.nodes.repeat_interleave(n, dim=0)
    pairs[:, layout.desired] = goals.repeat(n, 1)
    # Two cells at 0.3 cells per step: 7 steps; edges beyond max_edge are not imagined
    lengths = th.full((n, n), 7.0)
    index = {tuple(goal.tolist()): i for i, goal in enumerate(goals)}
    a, b, c, d = (index[tuple(position.tolist())] for position in positions)
    lengths[c, a] = 1000.0
    crossed = planner.crossings(pairs, lengths)
    assert crossed[a, b] and crossed[b, a]
    assert not crossed[c, d] and not crossed[d, c] and not crossed[a, c] and not crossed[c, a]
    # Too short to reach the hole: 2 steps from (0.5, 1.5) end at (1.1, 1.5), in the hole's cell; 1 step does not
    lengths[a, b] = 1.0
    assert not planner.crossings(pairs, lengths)[a, b]
    lengths[a, b] = 2.0
    assert planner.crossings(pairs, lengths)[a, b]


def test_waypoint_nodes_save_and_load_and_the_graph_is_built_again(tmp_path):
    model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=True, **TINY)
    model.learn(400)
    # Up to 200 nodes, none twice, from the states stored when the first update came (100 random steps)
    nodes = model.planner.nodes
    assert 10 < len(nodes) <= 200 and len(th.unique(nodes, dim=0)) == len(nodes)
    observations = model.env.reset()
    actions = model.predict(observations, deterministic=True)[0]
    edges = model.planner.graph.edges
    model.save(tmp_path / "model")
    # A plan reads w of the nodes' goals from the env: a model loaded without one says so, and acts without a plan
    with pytest.warns(UserWarning, match="head straight for the goal until it has one"):
        without_env = RFPG.load(tmp_path / "model")
    assert without_env.policy.goal_planner is None
    without_env.predict(observations, deterministic=True)
    without_env.set_env(goal_lake())
    assert without_env.policy.goal_planner == without_env.planner.retarget
    loaded = RFPG.load(tmp_path / "model", env=goal_lake(max_episode_steps=50))
    assert th.equal(loaded.planner.nodes, model.planner.nodes) and loaded.planner.graph is None
    # The thresholds come from the saved model, not from the env (whose time limit is 50)
    assert loaded.planner.min_distance == model.planner.min_distance == pytest.approx(100 / 15)
    np.testing.assert_array_equal(loaded.predict(observations, deterministic=True)[0], actions)
    # Built again from the loaded G, not unpickled
    assert loaded.planner.graph is not None and th.equal(loaded.planner.graph.edges, edges)


def test_waypoints_at_evaluation_only_leave_training_as_it_is():
    # Planning deterministic actions only, the planner draws its nodes without moving the generators on
    def trained(waypoints):
        model = RFPG("MultiInputPolicy", goal_lake(), seed=0, waypoints=waypoints, **TINY)
        if waypoints:
            model.planner.in_training = False
        return model.learn(300).get_parameters()

    assert nested_equal(trained(True), trained(False))


@pytest.mark.parametrize("predict_with_target", [True, False])
def test_evaluations_leave_training_as_it_is(predict_with_target):
    # EvalCallback's deterministic decisions, from A or A-target and planned on the graph they build, move no generator
    # of the training run and leave its plans as they are: a run with evaluations trains as one without
    def trained(evaluate):
        model = RFPG("MultiInputPolicy", goal_lake(), seed=0, predict_with_target=predict_with_target, **TINY)
        callback = EvalCallback(Monitor(goal_lake_env()), eval_freq=100, n_eval_episodes=2) if evaluate else None
        return model.learn(300, callback=callback).get_parameters()

    assert nested_equal(trained(True), trained(False))
