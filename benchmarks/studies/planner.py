"""What a controller that knows the map reaches: the ceiling of each lake in the suites, not a learner.

The controller plans once per map, a shortest path of frozen cells from the start to the goal (breadth-first over the
8 neighbours, with no diagonal step past a hole's corner), and then heads at full speed for the centre of the next
cell on it. It sees the map, which no learner here does, and it ignores the slip, so its success is a lower bound on
what a policy can reach on that lake, from the fixed start. Writes ``benchmarks/results/planner.md``::

    python -m benchmarks.studies.planner --episodes 100
"""

import argparse
import collections
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from benchmarks.studies.random_policy import episode_outcomes
from benchmarks.suite import LAKE4, LAKE8, RANDOM_LAKES

NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


def shortest_path(desc: np.ndarray) -> list[tuple[int, int]]:
    """Cells (row, column) of a shortest path of frozen cells from ``S`` to ``G``, both included."""
    n = len(desc)
    start = tuple(int(i) for i in np.argwhere(desc == "S")[0])
    goal = tuple(int(i) for i in np.argwhere(desc == "G")[0])
    previous: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
    queue = collections.deque([start])
    while queue:
        row, column = queue.popleft()
        for dr, dc in NEIGHBOURS:
            cell = (row + dr, column + dc)
            if not (0 <= cell[0] < n and 0 <= cell[1] < n) or cell in previous or desc[cell] == "H":
                continue
            if dr != 0 and dc != 0 and "H" in (desc[row + dr, column], desc[row, column + dc]):
                continue  # a diagonal step would cut a hole's corner
            previous[cell] = (row, column)
            queue.append(cell)
    if goal not in previous:
        raise ValueError("The goal cannot be reached from the start")
    path = [goal]
    while previous[path[-1]] is not None:
        path.append(previous[path[-1]])  # type: ignore[arg-type]
    return path[::-1]


def planner_outcomes(env_id: str, env_kwargs: dict, episodes: int) -> dict[str, float]:
    """Fractions of episodes from the fixed start that end in the goal, a hole or the time limit."""
    env = gym.make(env_id, **env_kwargs)
    lake = env.unwrapped
    waypoints = [np.array([column + 0.5, row + 0.5]) for row, column in shortest_path(lake.desc.astype(str))]

    def new_policy() -> Callable[[np.ndarray], np.ndarray]:
        next_waypoint = 1

        def policy(obs: np.ndarray) -> np.ndarray:
            nonlocal next_waypoint
            while next_waypoint < len(waypoints) - 1 and np.linalg.norm(waypoints[next_waypoint] - lake.position) < 0.25:
                next_waypoint += 1
            offset = waypoints[next_waypoint] - lake.position
            distance = max(float(np.linalg.norm(offset)), 1e-6)
            return (offset / distance * min(1.0, distance / lake.speed)).astype(np.float32)

        return policy

    return episode_outcomes(env, new_policy, episodes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--output", type=Path, default=Path(__file__).parents[1] / "results" / "planner.md")
    args = parser.parse_args()

    lines = [
        f"# A controller that knows the map ({args.episodes} episodes from the fixed start, 10 % slip)",
        "",
        "Written by `python -m benchmarks.studies.planner`. It follows a shortest path of frozen cells at full speed "
        "(`benchmarks/studies/planner.py`): what a policy can reach on each lake, at least. It is no learner, and no "
        "baseline.",
        "",
        "| env | goal | hole | time limit |",
        "|---|---|---|---|",
    ]
    lakes = {LAKE4: (LAKE4, {}), LAKE8: (LAKE8, {})}
    lakes.update({name: (task.env_id, task.env_kwargs) for name, task in RANDOM_LAKES.items()})
    for name, (env_id, env_kwargs) in lakes.items():
        fractions = planner_outcomes(env_id, env_kwargs, args.episodes)
        cells = " | ".join(f"{100 * fractions[key]:.0f} %" for key in ("goal", "hole", "time limit"))
        lines.append(f"| {name} | {cells} |")
        print(lines[-1], flush=True)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
