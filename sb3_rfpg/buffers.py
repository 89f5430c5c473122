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

    def add(  # type: ignore[override]
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        super().add(obs, next_obs, action, read_state_quantities(infos), done, infos)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> StateQuantitySamples:  # type: ignore[override]
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        if self.optimize_memory_usage:
            next_obs = self._normalize_obs(self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :], env)
        else:
            next_obs = self._normalize_obs(self.next_observations[batch_inds, env_indices, :], env)
        data = (
            self._normalize_obs(self.observations[batch_inds, env_indices, :], env),
            self.actions[batch_inds, env_indices, :],
            next_obs,
            # Only terminal states count as done: time-limit truncations are bootstrapped
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(-1, 1),
            # w is never normalised, unlike a reward
            self.state_quantities[batch_inds, env_indices].reshape(-1, 1),
        )
        return StateQuantitySamples(*tuple(map(self.to_torch, data)))
