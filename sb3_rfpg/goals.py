"""Goal-conditioned RFPG: a replay buffer that relabels goals and recomputes w for them with the env."""

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from stable_baselines3.her.goal_selection_strategy import KEY_TO_GOAL_STRATEGY, GoalSelectionStrategy

from sb3_rfpg.buffers import StateQuantityReplayBuffer, StateQuantitySamples
from sb3_rfpg.features import GoalLayout, is_goal_space

STATE_QUANTITY_METHOD = "compute_state_quantity"


def check_state_quantity_method(env: VecEnv) -> None:
    """:raises ValueError: if the goal env has no ``compute_state_quantity``, with what to do instead"""
    try:
        env.get_attr(STATE_QUANTITY_METHOD, indices=[0])
    except AttributeError:
        has_reward = env.has_attr("compute_reward")
        raise ValueError(
            f"Goal-conditioned RFPG recomputes w for relabelled goals with the env's "
            f"{STATE_QUANTITY_METHOD}(achieved_goal, desired_goal, info) (vectorised, as compute_reward: +1 target, "
            f"-1 failure, 0 otherwise), which this env does not have"
            + (". Its compute_reward does not say which value means success (Fetch: 0, PointMaze: 1)" if has_reward else "")
            + ": wrap it with sb3_rfpg.GoalStateQuantityWrapper(env, distance_threshold=...) or with is_target "
            "and is_failure predicates."
        ) from None


class GoalStateQuantityReplayBuffer(StateQuantityReplayBuffer):
    """
    Replay buffer for goal-conditioned tasks that relabels goals (hindsight experience replay, Andrychowicz et al.
    2017, as SB3's ``HerReplayBuffer``) and recomputes the state quantity w for each relabelled goal.

    Observations are ``GoalEnv`` dicts; the buffer stores them flat (``GoalLayout``) and samples flat tensors, so
    that RFPG's networks see the observation, the achieved goal and the desired goal as one vector. A fraction
    ``n_sampled_goal / (n_sampled_goal + 1)`` of each batch is relabelled: the desired goal of s and s' becomes an
    achieved goal of the same episode (``goal_selection_strategy``), and then

    - w of s' is the env's ``compute_state_quantity(achieved_goal, new_goal, info)``, except that a stored failure
      (w = -1) stays a failure under every goal;
    - s' is terminal under the new goal where w != 0 or where the stored episode ended for a reason that has nothing
      to do with the goal (a terminal state whose stored w is not +1); reaching the desired goal ends nothing under
      another goal;
    - the outcome of the segment (``steps_to_outcome``, ``outcomes``) is the first special state under the new goal
      from s on, found again in the stored episode.

    ``sample_targets()`` draws transitions relabelled with their own next achieved goal, which reach their goal by
    construction: target transitions exist from the first episode on. Only complete episodes are sampled.

    :param buffer_size: Max number of elements in the buffer
    :param observation_space: the ``GoalEnv`` observation space (a ``Dict``)
    :param action_space: Action space
    :param env: the training env, whose ``compute_state_quantity`` recomputes w (None: set later with ``set_env``)
    :param device: PyTorch device
    :param n_envs: Number of parallel environments
    :param optimize_memory_usage: not supported (the relabelled goals need each transition's next observation)
    :param handle_timeout_termination: Handle timeout termination (due to timelimit) separately and treat the task
        as infinite horizon task
    :param n_sampled_goal: number of relabelled transitions per real transition; 0 relabels nothing. The default, 1,
        keeps the desired goal in half of each batch (SB3's ``HerReplayBuffer`` has 4): G must also learn the values
        of the desired goals from states far from them, which relabelled goals, achieved later in the same episode,
        seldom pair
    :param goal_selection_strategy: ``"future"`` (an achieved goal of a later step of the episode), ``"final"`` (the
        episode's last achieved goal) or ``"episode"`` (any achieved goal of the episode)
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        env: VecEnv | None,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_sampled_goal: int = 1,
        goal_selection_strategy: GoalSelectionStrategy | str = "future",
    ):
        if optimize_memory_usage:
            raise ValueError("GoalStateQuantityReplayBuffer does not support optimize_memory_usage=True")
        if n_sampled_goal < 0:
            raise ValueError(f"n_sampled_goal must be a number of relabelled goals >= 0, got {n_sampled_goal}")
        if isinstance(goal_selection_strategy, str):
            if goal_selection_strategy.lower() not in KEY_TO_GOAL_STRATEGY:
                raise ValueError(
                    f"goal_selection_strategy must be one of {sorted(KEY_TO_GOAL_STRATEGY)}, got {goal_selection_strategy!r}"
                )
            goal_selection_strategy = KEY_TO_GOAL_STRATEGY[goal_selection_strategy.lower()]
        self.layout = GoalLayout(observation_space)
        super().__init__(
            buffer_size,
            self.layout.flat_space,
            action_space,
            device=device,
            n_envs=n_envs,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.goal_observation_space = observation_space
        self.env: VecEnv | None = None
        if env is not None:
            self.set_env(env)
        self.n_sampled_goal = n_sampled_goal
        self.goal_selection_strategy = goal_selection_strategy
        self.relabel_ratio = 1 - 1.0 / (n_sampled_goal + 1)
        # The episode of each stored transition: where it starts and how long it is (0: still running, or overwritten)
        self.ep_start = np.zeros((self.buffer_size, self.n_envs), dtype=np.int64)
        self.ep_length = np.zeros((self.buffer_size, self.n_envs), dtype=np.int64)
        self._current_ep_start = np.zeros(self.n_envs, dtype=np.int64)

    def __getstate__(self) -> dict[str, Any]:
        # The env cannot be pickled: RFPG.load_replay_buffer sets it again
        state = self.__dict__.copy()
        del state["env"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.env = None

    def set_env(self, env: VecEnv) -> None:
        """Set the env whose ``compute_state_quantity`` recomputes w (after loading the buffer)."""
        check_state_quantity_method(env)
        self.env = env

    @property
    def relabels(self) -> bool:
        """Whether the buffer relabels goals: then every complete episode holds target transitions."""
        return self.n_sampled_goal > 0

    @property
    def has_complete_episode(self) -> bool:
        """Whether a complete episode is stored: the last that an env completed, read at its last transition."""
        last = (self._current_ep_start - 1) % self.buffer_size
        return bool((self.ep_length[last, np.arange(self.n_envs)] > 0).any())

    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        next_obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        # An episode that the new transition overwrites is removed whole: its relabelled goals would be gone
        for env_idx in range(self.n_envs):
            length = self.ep_length[self.pos, env_idx]
            if length > 0:
                old_start = self.ep_start[self.pos, env_idx]
                self.ep_length[np.arange(old_start, old_start + length) % self.buffer_size, env_idx] = 0
        self.ep_start[self.pos] = self._current_ep_start
        pos = self.pos
        super().add(self.layout.flatten(obs), self.layout.flatten(next_obs), action, reward, done, infos)
        for done_idx in np.flatnonzero(done):
            episode_start = int(self._current_ep_start[done_idx])
            end = pos + 1 if pos >= episode_start else pos + 1 + self.buffer_size
            self.ep_length[np.arange(episode_start, end) % self.buffer_size, done_idx] = end - episode_start
            self._current_ep_start[done_idx] = self.pos

    def _normalize_obs(self, obs: Any, env: VecNormalize | None = None) -> Any:  # type: ignore[override]
        if env is None:
            return obs
        return self.layout.flatten(cast(dict[str, np.ndarray], env.normalize_obs(self.layout.unflatten(obs))))

    def compute_state_quantities(self, achieved_goals: np.ndarray, desired_goals: np.ndarray) -> np.ndarray:
        """w of the env's ``compute_state_quantity`` for batches of goals (in the env's own units), float32."""
        if self.env is None:
            raise RuntimeError(
                "w of a goal comes from the env's compute_reward, and this model has no env: load it with its env, "
                "RFPG.load(path, env=env), or call model.set_env(env)"
            )
        shape = self.layout.boxes["achieved_goal"].shape
        w = self.env.env_method(
            STATE_QUANTITY_METHOD,
            achieved_goals.reshape(-1, *shape),
            desired_goals.reshape(-1, *shape),
            [{}] * len(achieved_goals),
            indices=[0],
        )[0]
        return np.asarray(w, dtype=np.float32).reshape(len(achieved_goals))

    def imagined_state_quantities(self, states: th.Tensor, env: VecNormalize | None = None) -> th.Tensor:
        """
        w of imagined flat goal-conditioned states from their achieved and desired goals (``compute_state_quantities``),
        in the shape of ``states`` with one column.

        :param env: the ``VecNormalize`` that normalised ``states``, if any: w is read in the env's own units
        """
        flat = states.reshape(-1, states.shape[-1]).cpu().numpy()
        if env is not None:
            flat = self.layout.flatten(cast(dict[str, np.ndarray], env.unnormalize_obs(self.layout.unflatten(flat))))
        w = self.compute_state_quantities(flat[:, self.layout.achieved], flat[:, self.layout.desired])
        return th.as_tensor(w, device=states.device).reshape(*states.shape[:-1], 1)

    def _complete_transitions(self) -> np.ndarray:
        """Flat indices ``pos * n_envs + env`` of the transitions of complete episodes."""
        upper = self.buffer_size if self.full else self.pos
        return np.flatnonzero(self.ep_length[:upper] > 0)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> StateQuantitySamples:  # type: ignore[override]
        """``batch_size`` transitions of complete episodes; ``n_sampled_goal`` of every ``n_sampled_goal + 1`` relabelled."""
        complete = self._complete_transitions()
        if len(complete) == 0:
            raise RuntimeError(
                "No complete episode is stored yet: raise learning_starts above the length of an episode, "
                "as for SB3's HerReplayBuffer"
            )
        chosen = np.random.choice(complete, size=batch_size, replace=True)
        batch_inds, env_indices = chosen // self.n_envs, chosen % self.n_envs
        n_relabelled = int(self.relabel_ratio * batch_size)
        real = self._get_samples(batch_inds[n_relabelled:], env=env, env_indices=env_indices[n_relabelled:])
        if n_relabelled == 0:
            return real
        relabelled = self._relabelled_samples(batch_inds[:n_relabelled], env_indices[:n_relabelled], None, env)
        return StateQuantitySamples(*(th.cat(pair) for pair in zip(relabelled, real, strict=True)))

    def sample_targets(self, batch_size: int, env: VecNormalize | None = None) -> StateQuantitySamples | None:
        """
        Transitions into a target state: relabelled with their own next achieved goal when the buffer relabels, the
        stored ones into the desired goal otherwise.

        :return: ``batch_size`` samples, or None if there are none yet
        """
        if not self.relabels:
            return super().sample_targets(batch_size, env)
        # A stored failure stays one under every goal
        candidates = self._complete_transitions()
        candidates = candidates[self.state_quantities.ravel()[candidates] >= 0]
        if len(candidates) == 0:
            return None
        chosen = candidates[np.random.randint(0, len(candidates), size=batch_size)]
        batch_inds, env_indices = chosen // self.n_envs, chosen % self.n_envs
        return self._relabelled_samples(batch_inds, env_indices, batch_inds, env)

    def _goal_indices(self, batch_inds: np.ndarray, env_indices: np.ndarray) -> np.ndarray:
        """Positions of the transitions whose next achieved goal becomes the new goal (``goal_selection_strategy``)."""
        starts = self.ep_start[batch_inds, env_indices]
        lengths = self.ep_length[batch_inds, env_indices]
        in_episode = (batch_inds - starts) % self.buffer_size
        if self.goal_selection_strategy == GoalSelectionStrategy.FINAL:
            goal_in_episode = lengths - 1
        elif self.goal_selection_strategy == GoalSelectionStrategy.FUTURE:
            goal_in_episode = np.random.randint(in_episode, lengths)
        else:
            goal_in_episode = np.random.randint(0, lengths)
        return (starts + goal_in_episode) % self.buffer_size

    def _relabelled_samples(
        self,
        batch_inds: np.ndarray,
        env_indices: np.ndarray,
        goal_inds: np.ndarray | None = None,
        env: VecNormalize | None = None,
    ) -> StateQuantitySamples:
        """
        The transitions at ``batch_inds`` with the desired goal replaced by the next achieved goal of the transitions
        at ``goal_inds`` (None: drawn by ``goal_selection_strategy``), and w, the episode end and the segment's outcome
        recomputed for it.
        """
        layout = self.layout
        if goal_inds is None:
            goal_inds = self._goal_indices(batch_inds, env_indices)
        goals = self.next_observations[goal_inds, env_indices][:, layout.achieved]
        observations = self.observations[batch_inds, env_indices].copy()
        next_observations = self.next_observations[batch_inds, env_indices].copy()
        observations[:, layout.desired] = goals
        next_observations[:, layout.desired] = goals

        # The later steps of the episode from s on, under the new goal, up to the step that achieved it (whose w is
        # its own target's) or to the end of the episode for a goal achieved before s: (batch, longest scan)
        starts = self.ep_start[batch_inds, env_indices]
        in_episode = (batch_inds - starts) % self.buffer_size
        steps_left = self.ep_length[batch_inds, env_indices] - in_episode
        goal_offsets = (goal_inds - batch_inds) % self.buffer_size
        scan_lengths = np.where(goal_offsets < steps_left, goal_offsets + 1, steps_left)
        offsets = np.arange(scan_lengths.max())
        in_reach = offsets[None, :] < scan_lengths[:, None]
        positions = (batch_inds[:, None] + np.minimum(offsets[None, :], scan_lengths[:, None] - 1)) % self.buffer_size
        columns = np.broadcast_to(env_indices[:, None], positions.shape)
        stored_w = self.state_quantities[positions, columns]
        # w only where the scan reaches; the rest is never read
        w = np.zeros(positions.shape, dtype=np.float32)
        w[in_reach] = self.compute_state_quantities(
            self.next_observations[positions[in_reach], columns[in_reach]][:, layout.achieved],
            goals[np.nonzero(in_reach)[0]],
        )
        # A failure stays a failure; a terminal state that is not the desired goal's target ends every episode
        w = np.where(stored_w < 0, stored_w, w)
        terminal = self.dones[positions, columns] * (1 - self.timeouts[positions, columns]) > 0
        ends_here = ((w != 0) | (terminal & (stored_w <= 0))) & in_reach
        found = ends_here.any(axis=1)
        first = ends_here.argmax(axis=1)
        rows = np.arange(len(batch_inds))
        data = (
            self._normalize_obs(observations, env),
            self.actions[batch_inds, env_indices],
            self._normalize_obs(next_observations, env),
            (terminal[:, 0] & (stored_w[:, 0] <= 0)).astype(np.float32).reshape(-1, 1),
            w[:, 0].reshape(-1, 1),
            np.where(found, first + 1, -1).astype(np.int32).reshape(-1, 1),
            np.where(found, w[rows, first], 0.0).astype(np.float32).reshape(-1, 1),
        )
        return StateQuantitySamples(*tuple(map(self.to_torch, data)))


def replay_buffer_class_for(
    observation_space: spaces.Space, replay_buffer_class: type[ReplayBuffer] | None
) -> type[ReplayBuffer]:
    """
    The replay buffer class of a task: ``replay_buffer_class`` where it suits the observations, else the default
    (``GoalStateQuantityReplayBuffer`` for a goal-conditioned task, ``StateQuantityReplayBuffer`` for a Box task).

    :raises ValueError: if the given class reads rewards (no ``StateQuantityReplayBuffer``) or does not suit the
        observations, with the kind that does
    """
    goal_task = is_goal_space(observation_space)
    if replay_buffer_class is not None and not issubclass(replay_buffer_class, StateQuantityReplayBuffer):
        raise ValueError(
            f"RFPG learns from the state quantity, not the reward: replay_buffer_class must be a subclass of "
            f"sb3_rfpg.StateQuantityReplayBuffer, got {replay_buffer_class.__name__}"
        )
    if replay_buffer_class is None:
        return GoalStateQuantityReplayBuffer if goal_task else StateQuantityReplayBuffer
    if goal_task != issubclass(replay_buffer_class, GoalStateQuantityReplayBuffer):
        raise ValueError(
            "A goal-conditioned task (Dict observations) needs a subclass of sb3_rfpg.GoalStateQuantityReplayBuffer, "
            "and a Box task another StateQuantityReplayBuffer: "
            f"got {replay_buffer_class.__name__} for {type(observation_space).__name__} observations"
        )
    return replay_buffer_class
