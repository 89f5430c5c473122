"""
Waypoints to far goals: a graph over remembered achieved goals whose edges are the number of steps that the
goal-conditioned value G says separate two of them, and the next waypoint on the shortest path from a state to a goal
(Search on the Replay Buffer, Eysenbach et al., 2019).

Under eq. 5 a target d steps away is worth gamma^d, so a value V in (0, 1] stands for log(V) / log(gamma) steps.
"""

import math
from typing import NamedTuple

import torch as th


def steps_from_values(values: th.Tensor, gamma: float) -> th.Tensor:
    """
    The number of steps d that a goal-conditioned value V = gamma^d stands for, in the shape of ``values``: 0 at
    V >= 1, and infinite where V <= 0 (no known way to the goal).
    """
    steps = th.log(values.clamp(min=1e-12, max=1.0)) / math.log(gamma)
    return th.where(values > 0, steps, th.full_like(values, math.inf))


def shortest_paths(lengths: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """
    All-pairs shortest paths over a graph given by its edge lengths (Floyd-Warshall, vectorised over the pairs).

    :param lengths: the length of the edge from node i to node j, shape (n, n); infinite where there is none
    :return: the length of the shortest path from i to j, shape (n, n), and the node that follows i on it, shape (n, n)
        (-1 where j cannot be reached from i)
    """
    n = len(lengths)
    distances = lengths.clone()
    distances.fill_diagonal_(0.0)
    nodes = th.arange(n, device=lengths.device)
    next_hops = th.where(th.isfinite(distances), nodes.expand(n, n), th.full_like(distances, -1, dtype=th.long))
    for k in range(n):
        through_k = distances[:, k : k + 1] + distances[k : k + 1, :]
        shorter = through_k < distances
        distances = th.where(shorter, through_k, distances)
        next_hops = th.where(shorter, next_hops[:, k : k + 1].expand(n, n), next_hops)
    return distances, next_hops


class Waypoints(NamedTuple):
    """What ``WaypointGraph.next_waypoints`` decides for a batch of states."""

    #: the index of the waypoint among the graph's nodes, shape (batch,); -1 where the goal is taken directly
    nodes: th.Tensor
    #: the length of the planned path to the goal, shape (batch,); the direct distance where the goal is taken directly
    path_lengths: th.Tensor


class WaypointGraph:
    """
    A graph over remembered states (their achieved goals) with edges as long as the steps between them, cut beyond
    ``max_edge``, and the shortest paths through it.

    :param lengths: the steps from node i to node j, shape (n, n) (``steps_from_values`` of G)
    :param max_edge: the longest edge kept, in steps: beyond it G's distances are not trusted
    :param blocked: edges known to cross a failure, shape (n, n), removed whatever their length
    """

    def __init__(self, lengths: th.Tensor, max_edge: float, blocked: th.Tensor | None = None):
        self.max_edge = max_edge
        kept = lengths <= max_edge
        if blocked is not None:
            kept &= ~blocked
        self.edges = th.where(kept, lengths, th.full_like(lengths, math.inf))
        self.distances, self.next_hops = shortest_paths(self.edges)

    def path(self, start: int, end: int) -> list[int]:
        """The nodes of the shortest path from node ``start`` to node ``end``, both included; [] where there is none."""
        if self.next_hops[start, end] < 0:
            return []
        path = [start]
        while path[-1] != end:
            path.append(int(self.next_hops[path[-1], end]))
        return path

    def next_waypoints(self, to_nodes: th.Tensor, from_nodes: th.Tensor, direct: th.Tensor) -> Waypoints:
        """
        The first node of the shortest path from each state to its goal through the graph, or none where the goal is
        within ``max_edge`` steps or no path through the graph is shorter.

        :param to_nodes: the steps from each state to each node, shape (batch, n)
        :param from_nodes: the steps from each node to each state's goal, shape (batch, n)
        :param direct: the steps from each state to its goal, shape (batch,)
        """
        inf = th.full_like(to_nodes, math.inf)
        first = th.where(to_nodes <= self.max_edge, to_nodes, inf)
        last = th.where(from_nodes <= self.max_edge, from_nodes, inf)
        # The shortest way on from each node i to the goal: min over the last node j of d(i, j) + d(j, goal)
        onwards = (self.distances.unsqueeze(0) + last.unsqueeze(1)).min(dim=2).values
        path_lengths, nodes = (first + onwards).min(dim=1)
        take_goal = (direct <= self.max_edge) | ~(path_lengths < direct)
        return Waypoints(
            th.where(take_goal, th.full_like(nodes, -1), nodes),
            th.where(take_goal, direct, path_lengths),
        )
