from collections import deque
from typing import Any, NamedTuple

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

STATE_QUANTITY_KEY = "state_quantity"


class StateQuantitySamples(NamedTuple):
    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    state_quantities: th.Tensor
    # Steps from s to the special state that ended its stored segment (-1: not known yet, or a time-limit end)
    steps_to_outcome: th.Tensor
    # That special state's w: the outcome of the stored segment (0 where steps_to_outcome is -1)
    outcomes: th.Tensor


def read_state_quantities(infos: list[dict[str, Any]]) -> np.ndarray:
    """
    The state quantity w of eq. 3 of each env's new state, read from ``info["state_quantity"]``.

    :param infos: the ``infos`` returned by ``VecEnv.step``
    :return: array of shape (n_envs,)
    :raises ValueError: if an env does not report w, or reports a non-finite value or one outside [-1, 1]
    """
    quantities = np.empty(len(infos), dtype=np.float32)
    for env_idx, info in enumerate(infos):
        if STATE_QUANTITY_KEY not in info:
            raise ValueError(
                f"RFPG needs info['{STATE_QUANTITY_KEY}'] on every step (eq. 3: +1 for a target state, -1 for a failure "
                f"state, 0 otherwise), but env {env_idx} did not report it (info keys: {sorted(info)}). "
                "Return it from the env's step(), or wrap the env with sb3_rfpg.StateQuantityWrapper."
            )
        value = info[STATE_QUANTITY_KEY]
        try:
            w = float(value)
        except (TypeError, ValueError):
            w = float("nan")
        if not (np.isfinite(w) and -1.0 <= w <= 1.0):
            raise ValueError(
                f"info['{STATE_QUANTITY_KEY}'] must be a finite number in [-1, 1] (eq. 3: +1 target, -1 failure, "
                f"0 otherwise), env {env_idx} reported {value!r}"
            )
        quantities[env_idx] = w
    return quantities


class StateQuantityReplayBuffer(ReplayBuffer):
    """
    Replay buffer that stores the state quantity w of the next state (eq. 3) instead of a reward.

    ``add()`` reads w from ``infos[i]["state_quantity"]`` and ignores the reward it is given, so the reward
    never reaches the algorithm. Samples are ``StateQuantitySamples``, which have no reward field.
    Time-limit truncation is not a terminal state (``handle_timeout_termination``), as in ``ReplayBuffer``.

    The buffer also keeps the outcome of each stored segment: the w of the special state (a target, a failure or
    a terminal state) that ended it and how many steps each of its transitions was from there, ``steps_to_outcome``
    (1 for the transition into it). ``gamma ** steps_to_outcome * outcome`` is what the behaviour policy got from s,
    a lower bound of the value that RFPG can use (``RFPG(outcome_bound=True)``). A segment cut by the time limit, or
    one still running, has no outcome (-1).

    ``sample_targets()`` draws only transitions into a target state (w > 0): the rarest and the only source of
    positive value, which RFPG adds to every batch (``target_batch_size``). The buffer keeps their indices,
    found again only when a target transition is stored or overwritten.

    :param buffer_size: Max number of elements in the buffer
    :param observation_space: Observation space
    :param action_space: Action space
    :param device: PyTorch device
    :param n_envs: Number of parallel environments
    :param optimize_memory_usage: Enable a memory efficient variant of the replay buffer
    :param handle_timeout_termination: Handle timeout termination (due to timelimit)
        separately and treat the task as infinite horizon task.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # The parent's reward storage holds w: same array, no copy
        self.state_quantities = self.rewards
        self._target_indices: np.ndarray | None = None  # flat indices (pos * n_envs + env); None: to be found again
        self.steps_to_outcome = np.full((self.buffer_size, self.n_envs), -1, dtype=np.int32)
        self.outcomes = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        # The positions of each env's running segment, since its last special state
        self._segments: list[deque[int]] = [deque(maxlen=self.buffer_size) for _ in range(self.n_envs)]

    def add(  # type: ignore[override]
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        state_quantities = read_state_quantities(infos)
        if (state_quantities > 0).any() or (self.state_quantities[self.pos] > 0).any():
            self._target_indices = None
        pos = self.pos
        self.steps_to_outcome[pos] = -1
        self.outcomes[pos] = 0.0
        super().add(obs, next_obs, action, state_quantities, done, infos)
        truncated = self.timeouts[pos] > 0 if self.handle_timeout_termination else np.zeros(self.n_envs, dtype=bool)
        for env_idx, segment in enumerate(self._segments):
            segment.append(pos)
            if (done[env_idx] and not truncated[env_idx]) or state_quantities[env_idx] != 0:
                # The segment ends in a special state: each of its transitions learns how far it was and what it was
                positions = np.fromiter(segment, dtype=np.int64, count=len(segment))
                self.steps_to_outcome[positions, env_idx] = np.arange(len(positions), 0, -1)
                self.outcomes[positions, env_idx] = state_quantities[env_idx]
                segment.clear()
            elif done[env_idx]:
                segment.clear()  # the time limit: the episode's outcome is unknown

    def target_indices(self) -> np.ndarray:
        """Flat indices ``pos * n_envs + env`` of the stored transitions into a target state (w > 0)."""
        if self._target_indices is None:
            upper = self.buffer_size if self.full else self.pos
            self._target_indices = np.flatnonzero(self.state_quantities[:upper] > 0)
        indices = self._target_indices
        if self.optimize_memory_usage:
            # The transition at pos has lost its next observation
            indices = indices[indices // self.n_envs != self.pos]
        return indices

    def sample_targets(self, batch_size: int, env: VecNormalize | None = None) -> StateQuantitySamples | None:
        """
        Sample transitions into a target state (w > 0), uniformly among those stored.

        :return: ``batch_size`` samples, or None if the buffer holds no target transition yet
        """
        indices = self.target_indices()
        if len(indices) == 0:
            return None
        chosen = indices[np.random.randint(0, len(indices), size=batch_size)]
        return self._get_samples(chosen // self.n_envs, env=env, env_indices=chosen % self.n_envs)

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None, env_indices: np.ndarray | None = None
    ) -> StateQuantitySamples:
        if env_indices is None:
            env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        if self.optimize_memory_usage:
            next_obs = self._normalize_obs(self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :], env)
        else:
            next_obs = self._normalize_obs(self.next_observations[batch_inds, env_indices, :], env)
        observations = self._normalize_obs(self.observations[batch_inds, env_indices, :], env)
        # Box observations: VecNormalize gives an array back for an array
        assert isinstance(observations, np.ndarray) and isinstance(next_obs, np.ndarray)
        data = (
            observations,
            self.actions[batch_inds, env_indices, :],
            next_obs,
            # Only terminal states count as done: time-limit truncations are bootstrapped
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(-1, 1),
            # w is never normalised, unlike a reward
            self.state_quantities[batch_inds, env_indices].reshape(-1, 1),
            self.steps_to_outcome[batch_inds, env_indices].reshape(-1, 1),
            self.outcomes[batch_inds, env_indices].reshape(-1, 1),
        )
        return StateQuantitySamples(*(self.to_torch(array) for array in data))
