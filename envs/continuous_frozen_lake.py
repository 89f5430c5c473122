import heapq
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.toy_text.frozen_lake import MAPS, generate_random_map

# Colours of the rgb_array rendering, (R, G, B)
_COLOURS = {
    b"F": (204, 230, 255),
    b"S": (170, 210, 250),
    b"H": (30, 40, 70),
    b"G": (60, 180, 75),
}
_AGENT_COLOUR = (220, 40, 40)
REWARDS = ("sparse", "shaped", "goal_distance", "potential")
# Sub-cells per cell of the grid on which the geodesic distance to the goal is computed (reward="potential")
_POTENTIAL_RESOLUTION = 8
_GRID_COLOUR = (120, 140, 170)
# A 6x6 lake with no holes, the start in one corner and the goal in the other: its goal is out of reach of a random walk
# of single steps within 150 steps
OPEN_MAP = ["SFFFFF", "FFFFFF", "FFFFFF", "FFFFFF", "FFFFFF", "FFFFFG"]


def _load_map(desc: Sequence[str] | None, map_name: str | None, size: int, p: float, map_seed: int | None) -> np.ndarray:
    """The map as a square byte array, from ``desc``, Gymnasium's ``MAPS`` or ``generate_random_map``."""
    if desc is None:
        if map_name is None:
            desc = generate_random_map(size=size, p=p, seed=map_seed)
        elif map_name in MAPS:
            desc = MAPS[map_name]
        else:
            raise ValueError(f"Unknown map_name {map_name!r}: use one of {sorted(MAPS)}, pass `desc`, or None (random map)")
    lake = np.asarray(desc, dtype="c")
    if lake.ndim != 2 or lake.shape[0] != lake.shape[1]:
        raise ValueError(f"The lake must be square, got a map of shape {lake.shape}")
    unknown = set(lake.ravel().tobytes()) - set(b"SFHG")
    if unknown:
        raise ValueError(f"The map may only contain the letters S, F, H and G, found {sorted(chr(c) for c in unknown)}")
    for letter in ("S", "G"):
        count = int((lake == letter.encode()).sum())
        if count != 1:
            raise ValueError(f"The map must contain exactly one {letter} cell, found {count}")
    return lake


class ContinuousFrozenLakeEnv(gym.Env):
    """
    ## Description

    A continuous-state version of Gymnasium's FrozenLake, as used in §4.1 of
    "Reward-Free Reinforcement Learning Algorithm Using Prediction Network" (Yu, Feng, Liu).
    The agent glides over a square lake of ``n x n`` cells laid out by a FrozenLake map: frozen cells (F),
    the start cell (S), holes (H) and the goal (G). Its state is a continuous position and its action a
    commanded velocity. The ice is slippery: with probability ``slip_prob`` (10 % in the paper) the
    commanded direction is replaced by a uniformly random one, keeping its magnitude.

    The map is one of Gymnasium's own (``gymnasium.envs.toy_text.frozen_lake.MAPS``), a custom ``desc``
    or a map from ``generate_random_map``. Position ``(x, y)`` lies in the cell ``desc[int(y)][int(x)]``:
    ``x`` runs along a row of the map (left to right), ``y`` down its rows (top to bottom).

    ## Observation Space

    The observation is a `ndarray` with shape `(2,)`:

    | Num | Observation                          | Min | Max |
    |-----|--------------------------------------|-----|-----|
    | 0   | x, position along a row (in cells)   | 0   | n   |
    | 1   | y, position down the rows (in cells) | 0   | n   |

    ## Action Space

    The action is a `ndarray` with shape `(2,)`, the commanded velocity ``(vx, vy)`` in ``[-1, 1]``
    (values outside are clipped). A full action moves the agent ``speed`` cells in one step.
    The walls stop the agent: the new position is clipped to the lake.

    ## Rewards

    RFPG reads no reward. It reads the *state quantity* w of eq. 3, reported on every step as
    ``info["state_quantity"]``: +1 on entering the goal, -1 on entering a hole, 0 otherwise.
    ``state_quantity(positions)`` gives W(s) for any batch of positions.

    For the algorithms that need a reward:
    - ``reward="sparse"`` (default): r = w.
    - ``reward="shaped"``: eq. 1 of the paper, r = w - ||b * (s - s_g)||_m, the weighted m-norm of the
      distance to the centre of the goal cell, with the terminal w on top. ``b`` is ``reward_weights``
      (default ``1 / n`` per coordinate, so the penalty stays below ~1.5) and ``m`` is ``reward_norm``.
      With a terminal weight of 1, ending the episode in the nearest hole beats a long walk to the goal.
    - ``reward="goal_distance"``: the design a practitioner writes, r = c * w - d / n per step, with d the
      Euclidean distance to the centre of the goal cell and c = ``terminal_weight`` (default 10): the goal is
      worth more than any walk costs, and a hole more than the walk it saves.
    - ``reward="potential"``: potential-based shaping (Ng, Harada and Russell, 1999), r = c * w + g * Phi(s') - Phi(s),
      with Phi(s) = -D(s) / n, D(s) the geodesic distance (in cells) from s to the goal around the holes, c =
      ``terminal_weight`` and g = ``potential_gamma``, which must be the learner's discount. Phi is 0 at the goal and
      in the holes (where an episode ends), as the theorem requires, so the shaping leaves the optimal policy of the
      reward c * w unchanged. D is computed once per map, by Dijkstra's algorithm over a grid of 8 x 8 sub-cells per
      cell (8-connected); ``potential(positions)`` gives Phi for any batch of positions.

    ## Starting State

    ``start="fixed"`` (default): the centre of the start cell S.
    ``start="random"``: a uniform position in a uniformly drawn frozen cell (F or S), Algorithm 1's
    "randomly initialize the environment". ``reset(options={"start": ...})`` overrides it for one episode.

    ## Episode End

    1. Termination: the agent enters a hole (w = -1) or the goal (w = +1).
    2. Truncation: the registered ids add a ``TimeLimit`` (100 steps on the 4x4 lake, 200 on the 8x8 lake).

    ``info["is_success"]`` is ``True`` exactly when the goal was reached.

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import sb3_rfpg_envs
    >>> env = gym.make("ContinuousFrozenLake-v0", slip_prob=0.1, speed=0.3, start="random", reward="sparse")
    >>> env = gym.make("ContinuousFrozenLake-v0", desc=["SFH", "FFF", "HFG"])
    >>> env = gym.make("ContinuousFrozenLake-v0", map_name=None, size=6, p=0.8, map_seed=1)  # generate_random_map

    ```

    * ``desc``: a custom map (list of strings), overrides ``map_name``.
    * ``map_name``: ``"4x4"`` or ``"8x8"`` (Gymnasium's maps), or ``None`` for a random map.
    * ``size``, ``p``, ``map_seed``: passed to ``generate_random_map`` when ``desc`` and ``map_name`` are ``None``.
    * ``slip_prob``: probability that the commanded direction is replaced by a random one.
    * ``speed``: cells moved per step at full action.
    * ``start``: ``"fixed"`` or ``"random"``.
    * ``reward``, ``reward_weights``, ``reward_norm``, ``terminal_weight``, ``potential_gamma``: the reward, see above.
    * ``render_mode``: ``"rgb_array"`` (numpy only) or ``"human"`` (matplotlib window).

    ## Version History

    * v0: Initial version
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        render_mode: str | None = None,
        desc: Sequence[str] | None = None,
        map_name: str | None = "4x4",
        size: int = 8,
        p: float = 0.8,
        map_seed: int | None = None,
        slip_prob: float = 0.1,
        speed: float = 0.3,
        start: str = "fixed",
        reward: str = "sparse",
        reward_weights: Sequence[float] | None = None,
        reward_norm: float = 2.0,
        terminal_weight: float = 10.0,
        potential_gamma: float = 0.99,
    ):
        self.desc = _load_map(desc, map_name, size, p, map_seed)
        self.nrow, self.ncol = self.desc.shape
        if not 0.0 <= slip_prob <= 1.0:
            raise ValueError(f"slip_prob must be in [0, 1], got {slip_prob}")
        if not (np.isfinite(speed) and 0.0 < speed <= 1.0):
            raise ValueError(f"speed must be in (0, 1] cells per step so the agent cannot jump over a cell, got {speed}")
        if start not in ("fixed", "random"):
            raise ValueError(f"start must be 'fixed' or 'random', got {start!r}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if not (np.isfinite(terminal_weight) and terminal_weight > 0):
            raise ValueError(f"terminal_weight must be a positive number, got {terminal_weight}")
        if not 0.0 < potential_gamma <= 1.0:
            raise ValueError(f"potential_gamma must be in (0, 1], the learner's discount, got {potential_gamma}")
        if reward_weights is None:
            reward_weights = (1.0 / self.ncol, 1.0 / self.ncol)
        if len(reward_weights) != 2:
            raise ValueError(f"reward_weights needs one weight per coordinate (2), got {reward_weights}")
        if not reward_norm >= 1.0:
            raise ValueError(f"reward_norm must be a norm order >= 1, got {reward_norm}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")

        self.n = self.nrow
        self.slip_prob = float(slip_prob)
        self.speed = float(speed)
        self.start = start
        self.reward = reward
        self.reward_weights = np.asarray(reward_weights, dtype=np.float64)
        self.reward_norm = float(reward_norm)
        self.terminal_weight = float(terminal_weight)
        self.potential_gamma = float(potential_gamma)
        self.render_mode = render_mode

        # Cell centres, (x, y) order
        self.start_position = np.argwhere(self.desc == b"S")[0][::-1] + 0.5
        self.goal_position = np.argwhere(self.desc == b"G")[0][::-1] + 0.5
        self._frozen_cells = np.argwhere((self.desc == b"F") | (self.desc == b"S"))[:, ::-1]
        # W(s) of eq. 3 per cell, indexed [row, col]
        self._cell_quantity = np.select([self.desc == b"G", self.desc == b"H"], [1, -1], 0).astype(np.int8)

        # Geodesic distance to the goal per sub-cell, for reward="potential" (computed on first use)
        self._goal_distances: np.ndarray | None = None

        self.observation_space = spaces.Box(0.0, float(self.n), shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.position = self.start_position.copy()
        self._figure: Any = None

    def state_quantity(self, positions: np.ndarray) -> np.ndarray:
        """
        W(s) of eq. 3 for a batch of positions: +1 in the goal, -1 in a hole, 0 elsewhere.

        :param positions: positions (x, y), shape ``(..., 2)``
        :return: integer array of shape ``(...)``
        """
        positions = np.asarray(positions, dtype=np.float64)
        if positions.shape[-1:] != (2,):
            raise ValueError(f"positions must have shape (..., 2), got {positions.shape}")
        cells = np.clip(np.floor(positions).astype(np.int64), 0, self.n - 1)
        return self._cell_quantity[cells[..., 1], cells[..., 0]]

    def _geodesic_goal_distances(self) -> np.ndarray:
        """D per sub-cell, indexed [row, col]: the length of a shortest 8-connected path of sub-cell centres to the goal
        cell that enters no hole cell and cuts no hole's corner (infinite where none exists, and inside the holes)."""
        k = _POTENTIAL_RESOLUTION
        cells = np.kron(self._cell_quantity, np.ones((k, k), dtype=np.int8))  # W per sub-cell
        size = len(cells)
        distances = np.full((size, size), np.inf)
        queue = [(0.0, int(row), int(col)) for row, col in np.argwhere(cells == 1)]
        for _, row, col in queue:
            distances[row, col] = 0.0
        steps = [(dr, dc, np.hypot(dr, dc) / k) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
        while queue:
            distance, row, col = heapq.heappop(queue)
            if distance > distances[row, col]:
                continue
            for dr, dc, length in steps:
                r, c = row + dr, col + dc
                if not (0 <= r < size and 0 <= c < size) or cells[r, c] != 0 or distance + length >= distances[r, c]:
                    continue
                # A diagonal step may not cut a hole's corner
                if dr != 0 and dc != 0 and (cells[row + dr, col] == -1 or cells[row, col + dc] == -1):
                    continue
                distances[r, c] = distance + length
                heapq.heappush(queue, (distance + length, r, c))
        return distances

    def potential(self, positions: np.ndarray) -> np.ndarray:
        """
        Phi(s) = -D(s) / n of ``reward="potential"`` for a batch of positions: 0 in the goal and in the holes, and
        -2 where a frozen cell cannot reach the goal.

        :param positions: positions (x, y), shape ``(..., 2)``
        :return: float array of shape ``(...)``
        """
        if self._goal_distances is None:
            self._goal_distances = self._geodesic_goal_distances()
        positions = np.asarray(positions, dtype=np.float64)
        sub_cells = np.clip(np.floor(positions * _POTENTIAL_RESOLUTION).astype(np.int64), 0, len(self._goal_distances) - 1)
        distances = self._goal_distances[sub_cells[..., 1], sub_cells[..., 0]]
        potential = np.where(np.isfinite(distances), -distances / self.n, -2.0)
        return np.where(self.state_quantity(positions) != 0, 0.0, potential)

    def _reward(self, w: int, previous_position: np.ndarray) -> float:
        if self.reward == "sparse":
            return float(w)
        if self.reward == "potential":
            shaping = self.potential_gamma * self.potential(self.position) - self.potential(previous_position)
            return float(self.terminal_weight * w + shaping)
        if self.reward == "goal_distance":
            return float(self.terminal_weight * w - np.linalg.norm(self.position - self.goal_position) / self.n)
        # eq. 1: a weighted m-norm of the distance to the goal, as a penalty
        distance = np.linalg.norm(self.reward_weights * (self.position - self.goal_position), ord=self.reward_norm)
        return float(w - distance)

    def _observation(self) -> np.ndarray:
        return self.position.astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = (options or {}).get("start", self.start)
        if start == "fixed":
            self.position = self.start_position.copy()
        elif start == "random":
            cell = self._frozen_cells[self.np_random.integers(len(self._frozen_cells))]
            self.position = cell + self.np_random.uniform(0.0, 1.0, size=2)
        else:
            raise ValueError(f"options['start'] must be 'fixed' or 'random', got {start!r}")
        if self.render_mode == "human":
            self.render()
        return self._observation(), {"state_quantity": 0, "is_success": False}

    def step(self, action: np.ndarray):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,):
            raise ValueError(f"The action must be a velocity (vx, vy) of shape (2,), got shape {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"The action must be finite, got {action}")
        velocity = np.clip(action, -1.0, 1.0) * self.speed
        slipped = bool(self.np_random.random() < self.slip_prob)
        if slipped:
            angle = self.np_random.uniform(0.0, 2.0 * np.pi)
            velocity = np.linalg.norm(velocity) * np.array([np.cos(angle), np.sin(angle)])
        previous_position = self.position
        self.position = np.clip(self.position + velocity, 0.0, float(self.n))

        w = int(self.state_quantity(self.position))
        terminated = w != 0
        info = {"state_quantity": w, "is_success": w == 1, "slipped": slipped}
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._reward(w, previous_position), terminated, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. You can specify the render_mode "
                'at initialization, e.g. gym.make("ContinuousFrozenLake-v0", render_mode="rgb_array")'
            )
            return None
        frame = self._render_frame()
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._figure is None:
            plt.ion()
            self._figure = plt.figure("ContinuousFrozenLake")
            self._image = self._figure.gca().imshow(frame)
            self._figure.gca().set_axis_off()
        else:
            self._image.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def _render_frame(self, cell_px: int = 48) -> np.ndarray:
        size = self.n * cell_px
        frame = np.empty((size, size, 3), dtype=np.uint8)
        for (row, col), letter in np.ndenumerate(self.desc):
            frame[row * cell_px : (row + 1) * cell_px, col * cell_px : (col + 1) * cell_px] = _COLOURS[letter]
        frame[::cell_px, :] = _GRID_COLOUR
        frame[:, ::cell_px] = _GRID_COLOUR
        # The agent, a disc of radius 0.2 cells
        ys, xs = np.mgrid[0:size, 0:size] + 0.5
        agent = (xs - self.position[0] * cell_px) ** 2 + (ys - self.position[1] * cell_px) ** 2 <= (0.2 * cell_px) ** 2
        frame[agent] = _AGENT_COLOUR
        return frame

    def close(self):
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None
