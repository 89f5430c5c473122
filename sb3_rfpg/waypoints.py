"""
Waypoints to far goals: a graph over remembered achieved goals whose edges are the number of steps that the
goal-conditioned value G says separate two of them, and the next waypoint on the shortest path from a state to a goal
(Search on the Replay Buffer, Eysenbach et al., 2019).

Under eq. 5 a target d steps away is worth gamma^d, so a value V in (0, 1] stands for log(V) / log(gamma) steps.
"""

import math
import warnings
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import VecNormalize

from sb3_rfpg.buffers import StateQuantityReplayBuffer
from sb3_rfpg.imagination import Imagination

# After how many of RFPG's train() calls (5,000 env steps by default) the planner's nodes are drawn again, from the
# states of the last RECENT_EPISODES time limits of env steps: the current policy's (docs/research/goal_tasks.md,
# "Nodes from recent experience")
WAYPOINT_NODES_EVERY = 2_500
RECENT_EPISODES = 10
# After how many train() calls (1,000 env steps by default) the graph that plans the actions of training (``in_training``)
# is built again from G; a plan of a deterministic action builds it after every update of G
TRAINING_GRAPH_EVERY = 500
# How many edges one batch of imagined rollouts checks for failures
CROSSING_BATCH = 8_192
# The reach of a plan as shares of the episode's time limit: edges of at most LONGEST_EDGE of it are kept, a goal
# further than that, PLAN_BEYOND, is planned for, and the waypoint is at most FIRST_HOP of it from the state, but no
# nearer than SHORTEST_HOP steps, nor further than the longest edge (40, 40 and 20 steps of PointMaze Medium's 600, 13,
# 13 and 10 of the 8x8 goal lake's 200, 7, 7 and 7 of the 4x4 goal lake's 100: docs/research/goal_tasks.md, "The
# reach of a plan" and "The first hop"); the time limit assumed where the env has none
LONGEST_EDGE = 1 / 15
PLAN_BEYOND = LONGEST_EDGE
FIRST_HOP, SHORTEST_HOP = LONGEST_EDGE / 2, 10
DEFAULT_TIME_LIMIT = 600


def steps_from_values(values: th.Tensor, gamma: float) -> th.Tensor:
    """
    The number of steps d that a goal-conditioned value V = gamma^d stands for, in the shape of ``values``: 0 at
    V >= 1, and infinite where V <= 0 (no known way to the goal) or, under gamma = 0, where V < 1.
    """
    infinite = th.full_like(values, math.inf)
    if gamma <= 0.0:
        return th.where(values >= 1.0, th.zeros_like(values), infinite)
    steps = th.log(values.clamp(min=1e-12, max=1.0)) / math.log(gamma)
    return th.where(values > 0, steps, infinite)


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

    def next_waypoints(
        self,
        to_nodes: th.Tensor,
        from_nodes: th.Tensor,
        direct: th.Tensor,
        min_distance: float,
        reached: th.Tensor | None = None,
        max_hop: float | None = None,
    ) -> Waypoints:
        """
        For each state, the waypoint on the shortest path through the graph to its goal: the node of the path nearest
        its end that is still within ``max_hop`` steps of the state, or where the state already achieves that node's
        goal, the first node after it on the path that it does not. None where the goal is within ``min_distance``
        steps, where no path through the graph is shorter than the direct distance, or where the state achieves the
        goal of the path's last node.

        :param to_nodes: the steps from each state to each node, shape (batch, n)
        :param from_nodes: the steps from each node to each state's goal, shape (batch, n)
        :param direct: the steps from each state to its goal, shape (batch,)
        :param min_distance: the direct distance, in steps, beyond which a goal is planned for
        :param reached: whether each state already achieves each node's achieved goal (w = 1 there), shape (batch, n);
            None: no node is
        :param max_hop: the longest step from a state to its waypoint, in steps (None: ``max_edge``)
        """
        n = len(self.distances)
        inf = th.full_like(to_nodes, math.inf)
        reachable = to_nodes <= (self.max_edge if max_hop is None else max_hop)
        first = th.where(reachable, to_nodes, inf)
        last = th.where(from_nodes <= self.max_edge, from_nodes, inf)
        # Every path state -> i -> ... -> j -> goal, and the shortest: its first node i and last node j
        totals = first.unsqueeze(2) + self.distances.unsqueeze(0) + last.unsqueeze(1)
        path_lengths, best = totals.flatten(start_dim=1).min(dim=1)
        first_nodes, last_nodes = best // n, best % n
        # The nodes k on that path (d(i, k) + d(k, j) = d(i, j)) within reach of the state, and the one nearest j
        to_last = self.distances[:, last_nodes].T
        through = self.distances[first_nodes] + to_last
        on_path = (through <= self.distances[first_nodes, last_nodes].unsqueeze(1) + 1e-4) & reachable
        nodes = th.where(on_path, to_last, inf).argmin(dim=1)
        plan = (direct > min_distance) & (path_lengths < direct)
        if reached is not None:
            # A waypoint that the state has reached is passed: A would stay where it is, short of the goal
            rows = th.arange(len(nodes), device=nodes.device)
            for _ in range(n):
                hops = self.next_hops[nodes, last_nodes]
                passed = reached[rows, nodes] & (nodes != last_nodes) & (hops >= 0)
                if not passed.any():
                    break
                nodes = th.where(passed, hops, nodes)
            plan &= ~reached[rows, nodes]
        return Waypoints(th.where(plan, nodes, th.full_like(nodes, -1)), th.where(plan, path_lengths, direct))


def farthest_points(points: th.Tensor, n: int, first: int = 0) -> th.Tensor:
    """
    The indices of up to ``n`` of ``points`` (shape (m, dim)) picked one by one, each the farthest from those before,
    until every point is one of them.
    """
    chosen = [first]
    distances = (points - points[first]).norm(dim=1)
    for _ in range(min(n, len(points)) - 1):
        if distances.max() == 0:
            break
        chosen.append(int(distances.argmax()))
        distances = th.minimum(distances, (points - points[chosen[-1]]).norm(dim=1))
    return th.tensor(chosen, device=points.device)


class WaypointPlanner:
    """
    Waypoints for a goal-conditioned policy: a ``WaypointGraph`` over remembered states, whose edges G-target measures,
    and observations whose far goal is replaced by the next waypoint's achieved goal.

    The nodes are kept; the graph is built again from G-target at the first plan after ``update`` says that G has
    changed (a loaded model builds it from its own G).

    :param imagination: the rollouts of a goal-conditioned policy (whose ``goal_layout`` says where the goals lie in a
        flat observation): G-target's values under its discount are the distances, and an edge whose rollout through P
        meets w = -1 under its ``state_quantities`` is removed (``crossings``), and a waypoint whose goal a state
        achieves under them is passed (``WaypointGraph.next_waypoints``); without them neither is checked
    :param nodes: the nodes to start from (a saved model's), flat states of shape (n, obs_dim); None: none yet
    :param episode_steps: the time limit of the env's episodes (``sb3_rfpg.episodes.time_limit``; None:
        ``DEFAULT_TIME_LIMIT``), of which the thresholds below are shares
    :param n_nodes: the most remembered states in the graph
    :param max_edge: the longest edge kept, in steps (None: ``LONGEST_EDGE`` of the time limit)
    :param min_distance: the distance to a goal, in steps, beyond which it is planned for (None: ``PLAN_BEYOND`` of the
        time limit)
    :param max_hop: the longest distance from a state to its waypoint, in steps (None: ``FIRST_HOP`` of the time limit,
        within [``SHORTEST_HOP``, ``max_edge``]): G's distances from the state, which may be one that no stored state is
        near (such as a ball pressed against a wall), are trusted less than those between stored states
    :param in_training: also plan the actions that collect the experience (before exploration replaces any), on a graph
        built again every ``TRAINING_GRAPH_EVERY`` updates; False: deterministic actions only, and training is the same
        as without waypoints
    """

    def __init__(
        self,
        imagination: Imagination,
        nodes: np.ndarray | None = None,
        episode_steps: int | None = None,
        n_nodes: int = 200,
        max_edge: float | None = None,
        min_distance: float | None = None,
        max_hop: float | None = None,
        in_training: bool = False,
    ):
        assert imagination.policy.goal_layout is not None, "waypoints need a goal-conditioned policy"
        self.policy = imagination.policy
        self.layout = imagination.policy.goal_layout
        self.gamma = imagination.gamma
        self.state_quantities = imagination.state_quantities
        self.n_nodes = n_nodes
        self.episode_steps = limit = DEFAULT_TIME_LIMIT if episode_steps is None else episode_steps
        self.max_edge = LONGEST_EDGE * limit if max_edge is None else max_edge
        self.min_distance = PLAN_BEYOND * limit if min_distance is None else min_distance
        self.max_hop = min(max(FIRST_HOP * limit, SHORTEST_HOP), self.max_edge) if max_hop is None else max_hop
        self.in_training = in_training
        self.nodes = None if nodes is None else th.as_tensor(nodes, device=self.policy.device)
        # The nodes as an array, to save with the model (copied once per draw, not at every update)
        self._saved_nodes = nodes
        self.graph: WaypointGraph | None = None
        # The graph that plans the actions of training, and the updates of G since it was built
        self._training_graph: WaypointGraph | None = None
        self._training_graph_age = 0
        self._n_updates = 0
        # The steps from every node to the goals of the last plan, which stay the same through an episode, until G changes
        self._goal_steps: tuple[th.Tensor, th.Tensor] | None = None

    def steps(self, observations: th.Tensor) -> th.Tensor:
        """The steps from each flat observation to its desired goal that G-target reads, shape (batch,)."""
        with th.no_grad():
            values = self.policy.value_net_target(observations).min(dim=1).values
        return steps_from_values(values, self.gamma)

    def set_nodes(self, states: th.Tensor) -> None:
        """Nodes from flat remembered ``states`` (shape (m, obs_dim)), spread over their achieved goals."""
        achieved = states[:, self.layout.achieved]
        self.nodes = states[farthest_points(achieved, self.n_nodes)].clone()
        self._saved_nodes = self.nodes.cpu().numpy()
        self.graph = self._training_graph = None
        self._goal_steps = None

    def update(self, replay_buffer: StateQuantityReplayBuffer, env: VecNormalize | None = None) -> np.ndarray:
        """
        After an update of G: the graph is built again at the next plan, and every ``WAYPOINT_NODES_EVERY`` calls the
        nodes are drawn again from the ``recent_states`` that ``replay_buffer`` stores.

        :param env: the ``VecNormalize`` whose normalisation the stored states are read in, if any
        :return: the nodes, shape (n_nodes, obs_dim), to save with the model
        """
        self.graph = None
        self._goal_steps = None
        self._training_graph_age += 1
        if self.nodes is None or self._n_updates % WAYPOINT_NODES_EVERY == 0:
            self.set_nodes(self.recent_states(replay_buffer, env))
        self._n_updates += 1
        assert self._saved_nodes is not None
        return self._saved_nodes

    def recent_states(self, replay_buffer: StateQuantityReplayBuffer, env: VecNormalize | None = None) -> th.Tensor:
        """
        The flat states of the last ``RECENT_EPISODES`` time limits of env steps that ``replay_buffer`` stores, over all
        its envs: those of the current policy and its exploration, which G measures best. Read in order, with no draw,
        so that planning leaves the training run's generators as they are.
        """
        n_stored = replay_buffer.buffer_size if replay_buffer.full else replay_buffer.pos
        n_envs = replay_buffer.n_envs
        n_recent = min(n_stored, -(-RECENT_EPISODES * self.episode_steps // n_envs))
        positions = (replay_buffer.pos - 1 - np.arange(n_recent)) % replay_buffer.buffer_size
        samples = replay_buffer._get_samples(
            np.repeat(positions, n_envs), env=env, env_indices=np.tile(np.arange(n_envs), n_recent)
        )
        return samples.observations

    def _build(self) -> WaypointGraph:
        assert self.nodes is not None
        n = len(self.nodes)
        goals = self.nodes[:, self.layout.achieved]
        # From node i's state to node j's achieved goal
        pairs = self.nodes.repeat_interleave(n, dim=0)
        pairs[:, self.layout.desired] = goals.repeat(n, 1)
        lengths = self.steps(pairs).reshape(n, n)
        blocked = None if self.state_quantities is None else self.crossings(pairs, lengths)
        return WaypointGraph(lengths, self.max_edge, blocked)

    def crossings(self, pairs: th.Tensor, lengths: th.Tensor) -> th.Tensor:
        """
        The edges that cross a failure: from node i's state, A towards node j's achieved goal, imagined through P for as
        many steps as the edge is long, meets w = -1 before w = 1. Only the edges short enough to keep are imagined.

        :param pairs: node i's state with node j's achieved goal as its desired goal, flat, row i * n + j
        :param lengths: the steps from node i to node j, shape (n, n)
        :return: whether the edge from node i to node j crosses a failure, shape (n, n)
        """
        assert self.state_quantities is not None
        flat_lengths = lengths.flatten()
        edges = (flat_lengths <= self.max_edge).nonzero().squeeze(1)
        # Shortest first, so that a batch imagines about as many steps as its edges are long
        edges = edges[flat_lengths[edges].argsort()]
        crossed = th.zeros_like(flat_lengths, dtype=th.bool)
        with th.no_grad():
            # (split gives one empty batch where there is no edge)
            for batch in edges.split(CROSSING_BATCH) if len(edges) > 0 else ():
                obs, n_steps = pairs[batch], flat_lengths[batch].ceil()
                failed, ended = th.zeros_like(n_steps, dtype=th.bool), th.zeros_like(n_steps, dtype=th.bool)
                for step in range(int(n_steps.max().item())):
                    obs = self.policy.predictor(obs, self.policy.actor(obs))
                    w = self.state_quantities(obs).squeeze(1)
                    # A rollout still going has taken no more steps than its edge is long
                    failed |= ~ended & (w < 0)
                    ended |= (w != 0) | (step + 1 >= n_steps)
                    if ended.all():
                        break
                crossed[batch] = failed
        return crossed.reshape(lengths.shape)

    def current_graph(self) -> WaypointGraph:
        """The graph over the nodes from G-target as it is now, built where G has changed since the last one."""
        if self.graph is None:
            self.graph = self._build()
        return self.graph

    def training_graph(self) -> WaypointGraph:
        """The graph that plans the actions of training: the current one, at most ``TRAINING_GRAPH_EVERY`` updates old."""
        if self._training_graph is None or self._training_graph_age >= TRAINING_GRAPH_EVERY:
            self._training_graph, self._training_graph_age = self.current_graph(), 0
        return self._training_graph

    def goal_steps(self, desired_goals: th.Tensor) -> th.Tensor:
        """
        The steps from every node's state to each of the desired goals (shape (batch, goal_dim)), flat, row b * n + i.
        Kept until the goals or G change: an episode's decisions share them.
        """
        if self._goal_steps is not None and th.equal(self._goal_steps[0], desired_goals):
            return self._goal_steps[1]
        assert self.nodes is not None
        n = len(self.nodes)
        from_nodes = self.nodes.repeat(len(desired_goals), 1)
        from_nodes[:, self.layout.desired] = desired_goals.repeat_interleave(n, dim=0)
        steps = self.steps(from_nodes)
        self._goal_steps = (desired_goals.clone(), steps)
        return steps

    def goal_planner(self, has_env: bool) -> Callable[[th.Tensor, bool], th.Tensor] | None:
        """
        What the policy plans with (``RFPGPolicy.goal_planner``): ``retarget`` where the model has its env, whose
        ``compute_reward`` says which waypoints are reached; without one None, with a warning.
        """
        if has_env:
            return self.retarget
        warnings.warn(
            "This model plans waypoints with its env's compute_reward and has no env: its actions head straight for the "
            "goal until it has one (RFPG.load(path, env=env) or model.set_env(env))",
            stacklevel=3,
        )
        return None

    def retarget(self, observations: th.Tensor, deterministic: bool = True) -> th.Tensor:
        """
        The flat ``observations`` (shape (batch, obs_dim)) with each far goal replaced by its next waypoint's achieved
        goal (a new tensor; the same values where no goal is planned for, before any node is known, and for the actions
        of training unless ``in_training``).
        """
        if self.nodes is None or not (deterministic or self.in_training):
            return observations
        graph = self.current_graph() if deterministic else self.training_graph()
        direct = self.steps(observations)
        if not (direct > self.min_distance).any():
            # Every goal is near: no plan, nor the steps to and from the nodes that one reads
            return observations.clone()
        batch, n = len(observations), len(self.nodes)
        goals = self.nodes[:, self.layout.achieved]
        # Each state towards every node's achieved goal, and every node's state towards each state's goal
        towards_nodes = observations.repeat_interleave(n, dim=0)
        towards_nodes[:, self.layout.desired] = goals.repeat(batch, 1)
        to_nodes = self.steps(towards_nodes)
        to_goal = self.goal_steps(observations[:, self.layout.desired])
        # Whether each state achieves each node's goal already (no node is without the env's w)
        reached = None if self.state_quantities is None else (self.state_quantities(towards_nodes) > 0).reshape(batch, n)
        waypoints = graph.next_waypoints(
            to_nodes.reshape(batch, n), to_goal.reshape(batch, n), direct, self.min_distance, reached, self.max_hop
        )
        planned = waypoints.nodes >= 0
        retargeted = observations.clone()
        retargeted[planned, self.layout.desired] = goals[waypoints.nodes[planned]]
        return retargeted
