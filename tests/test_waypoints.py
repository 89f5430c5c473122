import math

import pytest
import torch as th

from sb3_rfpg.waypoints import WaypointGraph, shortest_paths, steps_from_values

INF = math.inf


def test_steps_from_values():
    values = th.tensor([0.9**3, 1.0, 0.9**0.5, 0.0, -0.5])
    steps = steps_from_values(values, gamma=0.9)
    assert steps[:3].tolist() == pytest.approx([3.0, 0.0, 0.5], abs=1e-5)
    assert th.isinf(steps[3:]).all()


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
    waypoints = graph.next_waypoints(to_nodes, from_nodes, direct=th.tensor([INF, 4.0]))
    # Far: through node 1, 3 + 10 + 1 = 14 steps (through node 0 it is 2 + 15 + 1); near: the goal itself
    assert waypoints.nodes.tolist() == [1, -1]
    assert waypoints.path_lengths.tolist() == [14.0, 4.0]


def test_no_waypoint_where_the_graph_is_no_shorter():
    graph = line_graph()
    to_nodes = th.tensor([[2.0, 3.0, 8.0, 13.0, 9.0]])
    from_nodes = th.tensor([[16.0, 11.0, 6.0, 1.0, 12.0]])
    # G reads the far goal as 12 steps away, shorter than the 14 through the graph; and no node within reach
    assert graph.next_waypoints(to_nodes, from_nodes, th.tensor([12.0])).nodes.tolist() == [-1]
    waypoints = graph.next_waypoints(to_nodes + 10.0, from_nodes, th.tensor([INF]))
    assert waypoints.nodes.tolist() == [-1] and math.isinf(waypoints.path_lengths.item())
