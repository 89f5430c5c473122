"""
Waypoints at evaluation only, on a trained goal-conditioned RFPG model of PointMaze Medium: the success of its
deterministic policy without and with a plan through a graph over states it visited (``sb3_rfpg.waypoints``'s rule),
for a few settings. Prints its results::

    python -m benchmarks.studies.waypoint_probe MODEL.zip N_NODES MAX_EDGES N_EPISODES MIN_DISTANCE LOOKAHEAD [--skip-base]
    python -m benchmarks.studies.waypoint_probe model.zip 200 40,60 60 60 1

MAX_EDGES is a comma-separated list; LOOKAHEAD 1 takes the node of the path nearest its end within reach of the state
(``WaypointGraph.next_waypoints``), 0 the path's first node. The nodes are farthest-point samples over the achieved
goals of 10 episodes of the model's own policy, with 30 % of its actions uniformly random.
"""

import sys
import time

import gymnasium as gym
import gymnasium_robotics
import numpy as np
import torch as th

from sb3_rfpg import RFPG, GoalStateQuantityWrapper
from sb3_rfpg.waypoints import WaypointGraph, steps_from_values

th.set_num_threads(1)
gym.register_envs(gymnasium_robotics)
MODEL = sys.argv[1]
N_NODES = int(sys.argv[2]) if len(sys.argv) > 2 else 200
EDGES = [float(x) for x in sys.argv[3].split(",")] if len(sys.argv) > 3 else [10.0, 20.0, 40.0]
N_EPISODES = int(sys.argv[4]) if len(sys.argv) > 4 else 30
FAR = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0  # min_distance
LOOKAHEAD = len(sys.argv) > 6 and sys.argv[6] == "1"


def make_env():
    return GoalStateQuantityWrapper(gym.make("PointMaze_Medium-v3", continuing_task=False), distance_threshold=0.45)


env = make_env()
model = RFPG.load(MODEL, env=env, device="cpu")
layout = model.policy.goal_layout
gamma = model.gamma


def values(flat: np.ndarray) -> th.Tensor:
    with th.no_grad():
        return model.value_net_target(th.as_tensor(flat, dtype=th.float32)).min(dim=1).values


def flat(obs: dict) -> np.ndarray:
    return layout.flatten({k: np.asarray(v, dtype=np.float32).reshape(-1, *np.shape(v)[-1:]) for k, v in obs.items()})


# Nodes: states the agent itself visited, acting with its policy towards the env's goals
rng = np.random.default_rng(0)
states = []
collect = make_env()
for episode in range(10):
    obs, _ = collect.reset(seed=50_000 + episode)
    done = False
    while not done:
        states.append(flat(obs)[0])
        action = model.predict(obs, deterministic=False)[0] if rng.random() > 0.3 else collect.action_space.sample()
        obs, _, terminated, truncated, _ = collect.step(action)
        done = terminated or truncated
states = np.array(states)
# Farthest-point sampling over the achieved goals
goals = states[:, layout.achieved]
chosen = [int(rng.integers(len(states)))]
dist = np.linalg.norm(goals - goals[chosen[0]], axis=1)
for _ in range(N_NODES - 1):
    chosen.append(int(dist.argmax()))
    dist = np.minimum(dist, np.linalg.norm(goals - goals[chosen[-1]], axis=1))
nodes = states[chosen]
node_goals = nodes[:, layout.achieved]
print(f"{len(states)} states collected, {len(nodes)} nodes", flush=True)

# Edge lengths: from node i (its state) to node j's achieved goal
n = len(nodes)
pairs = np.repeat(nodes, n, axis=0)
pairs[:, layout.desired] = np.tile(node_goals, (n, 1))
lengths = steps_from_values(values(pairs), gamma).reshape(n, n)
print(
    "edge length quantiles",
    np.quantile(lengths[th.isfinite(lengths)].numpy(), [0.05, 0.25, 0.5, 0.75, 0.95]).round(1),
    flush=True,
)


def evaluate(max_edge: float | None) -> tuple[float, float]:
    graph = WaypointGraph(lengths, max_edge) if max_edge is not None else None
    eval_env = make_env()
    successes, decision_time, decisions = 0, 0.0, 0
    for episode in range(N_EPISODES):
        obs, _ = eval_env.reset(seed=10_000 + episode)
        done = False
        while not done:
            acting = obs
            if graph is not None:
                start = time.perf_counter()
                s = flat(obs)
                to_nodes = np.repeat(s, n, axis=0)
                to_nodes[:, layout.desired] = node_goals
                from_nodes = nodes.copy()
                from_nodes[:, layout.desired] = s[0, layout.desired]
                v = values(np.concatenate([s, to_nodes, from_nodes]))
                d = steps_from_values(v, gamma)
                to_d, from_d, direct = d[1 : n + 1], d[n + 1 :], d[0]
                node = -1
                if direct > FAR:
                    inf = th.full_like(to_d, float("inf"))
                    first = th.where(to_d <= max_edge, to_d, inf)
                    last = th.where(from_d <= max_edge, from_d, inf)
                    total = first.unsqueeze(1) + graph.distances + last.unsqueeze(0)
                    best = int(total.argmin())
                    i, j = divmod(best, n)
                    if total[i, j] < direct:
                        path = graph.path(i, j)
                        # the farthest node along the path that is within reach of the state
                        reachable = [k for k in path if to_d[k] <= max_edge]
                        node = reachable[-1] if LOOKAHEAD else path[0]
                if node >= 0:
                    acting = {**obs, "desired_goal": node_goals[node].astype(obs["desired_goal"].dtype)}
                decision_time += time.perf_counter() - start
                decisions += 1
            obs, _, terminated, truncated, info = eval_env.step(model.predict(acting, deterministic=True)[0])
            done = terminated or truncated
        successes += info["state_quantity"] == 1
    return successes / N_EPISODES, 1e3 * decision_time / max(decisions, 1)


if "--skip-base" not in sys.argv:
    print("no waypoints", evaluate(None), flush=True)
for max_edge in EDGES:
    print("max_edge", max_edge, evaluate(max_edge), flush=True)
