import io
import pathlib
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, polyak_update
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_rfpg.buffers import StateQuantitySamples
from sb3_rfpg.episodes import settings_from_time_limit, time_limit
from sb3_rfpg.exploration import HeldRandomActions, deploys_target, stored_outcomes
from sb3_rfpg.features import check_observation_space, is_goal_space
from sb3_rfpg.goals import GoalStateQuantityReplayBuffer, replay_buffer_class_for
from sb3_rfpg.imagination import Imagination
from sb3_rfpg.model_file import check_model_file, network_shapes_checked
from sb3_rfpg.policies import Actor, MlpPolicy, MultiInputPolicy, RFPGPolicy, ValueNet
from sb3_rfpg.targets import TrainingBatch, outcome_bounded
from sb3_rfpg.waypoints import WaypointPlanner
from sb3_rfpg.world_model import PredictionNet

SelfRFPG = TypeVar("SelfRFPG", bound="RFPG")


class RFPG(OffPolicyAlgorithm):
    """
    Reward-Free Policy Gradient (RFPG)
    Paper: "Reward-Free Reinforcement Learning Algorithm Using Prediction Network", Yu, Feng and Liu.

    RFPG reads no reward: the env reports the state quantity w of eq. 3 in ``info["state_quantity"]`` (+1 target,
    -1 failure, 0 otherwise). The prediction network P(s, a) -> s' learns eq. 7, the state-value network G(s) eq. 5 and
    6, and the action network A(s) maximises G(P(s, A(s))) (eq. 4); A and G have soft-updated targets. Coordinates of
    the observation with an infinite bound (or one beyond 1e6) are standardised by running statistics, the others mapped
    by their bounds.
    The readings of the paper that RFPG always makes are class attributes. ``docs/algorithm.md`` maps each equation and
    line of Algorithm 1 to the code, with the measurement behind each default.

    :param policy: The policy model to use (MlpPolicy, MultiInputPolicy)
    :param env: The environment to learn from (if registered in Gym, can be str); it reports ``info["state_quantity"]``
    :param learning_rate: learning rate of the Adam optimizers of A, G and P, or a schedule of the progress remaining
    :param buffer_size: size of the replay buffer (the paper's experience pool R)
    :param learning_starts: how many steps of uniformly random actions to collect before learning starts; on a
        goal-conditioned task learning also waits for the first complete episode
    :param batch_size: Minibatch size n of each gradient update (Algorithm 1, line 8)
    :param tau: the soft update coefficient of A-target and G-target (Algorithm 1, line 12)
    :param gamma: the discount of eq. 5: a target k steps away is worth gamma^k. None: ``1 - 2 / T`` within
        [0.95, 0.99] for the env's time limit T, 0.99 from 200 steps on or without one; on a goal task
        ``d / (d + 1)`` for d = T / 10, beyond the farthest goal that A heads for without a waypoint (``sb3_rfpg.episodes``)
    :param train_freq: Update the model every ``train_freq`` steps, or a tuple like ``(5, "step")``; the default, one
        gradient step per two env steps, halves the time per env step, and 1 reaches a target in fewer env steps
    :param gradient_steps: How many gradient steps to do after each rollout (``-1``: as many as env steps)
    :param exploration_rate: epsilon of epsilon-greedy (Algorithm 1, line 6), a float or a schedule of the progress
        remaining
    :param random_action_repeat: the longest that a random action is held (a zeta-distributed duration,
        temporally-extended epsilon-greedy, Dabney et al., 2021); 1 is plain epsilon-greedy, for tasks where a held
        action soon ends in a failure, such as balancing a pole; None: T / 10 on a goal task, else 100 (``sb3_rfpg.episodes``)
    :param action_noise: optional action noise added to the action network's action (when it is taken)
    :param target_policy_noise: Standard deviation of the Gaussian noise on A-target's action in the value target
        (target policy smoothing, as in TD3); 0 disables it
    :param target_noise_clip: Limit for absolute value of the target policy smoothing noise
    :param n_action_samples: number of uniform random actions that the policy-improvement term compares with A(s)
        under G(P(s, .)), pulling A towards a better one where G is flat and eq. 4 has no gradient; 0: eq. 4 alone
    :param policy_delay: A and both targets are updated once every ``policy_delay`` gradient steps, P and G at every
        step (TD3's delayed policy updates); 1 updates all at every step, as Algorithm 1 does
    :param horizon: number of steps H that a value target imagines through P and A-target before it bootstraps from
        G-target, ending where P's end-of-episode model Ŵ says so; 1 is eq. 5's one-step target, cheaper where every
        target is a few steps away
    :param actor_horizon: number of imagined steps through P and A that eq. 4 looks ahead; 1 is eq. 4 as it reads.
        More helps where the way to a target first leads away from it (a wall between the two)
    :param predict_with_target: deterministic actions, as ``EvalCallback`` takes, come from A-target, the Polyak
        average of A. None: on a goal-conditioned task always (A turns towards each new goal from update to update,
        and its average is steadier); elsewhere while no target (w = +1) is stored, as where the only outcomes are
        failures (a pole to balance: G is level over the safe states, and A swings between updates), and from A once
        one is. True: always; False: never
    :param target_batch_size: number of transitions into a target state (w = +1) added to each batch, so that eq. 6
        and Ŵ see the rarest states at every step; 0 disables it
    :param waypoints: on a goal-conditioned task, actions towards a goal more than a tenth of the time limit away head
        for a waypoint through a graph over stored states that G measures, in training and in evaluation
        (``sb3_rfpg.waypoints``). None: on every goal-conditioned task; False where each decision must stay as cheap
        as A's alone (a plan costs about 1.5 ms on one CPU thread)
    :param replay_buffer_class: Replay buffer class to use, a ``StateQuantityReplayBuffer`` (the default for Box
        observations) or, for a goal-conditioned task, a ``GoalStateQuantityReplayBuffer`` (which relabels goals)
    :param replay_buffer_kwargs: Keyword arguments to pass to the replay buffer on creation
    :param optimize_memory_usage: Enable a memory efficient variant of the replay buffer at a cost of more complexity
    :param stats_window_size: Window size for the rollout logging, in episodes
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments to be passed to the policy on creation (``RFPGPolicy``'s parameters)
    :param verbose: Verbosity level: 0 for no output, 1 for info messages (the device, the wrappers, how the networks
        see the observation and when A takes over from A-target), 2 for debug messages
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run (auto: the GPU if possible)
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy, "MultiInputPolicy": MultiInputPolicy}
    policy: RFPGPolicy
    actor: Actor
    actor_target: Actor
    value_net: ValueNet
    value_net_target: ValueNet
    predictor: PredictionNet
    # The fixed readings of the paper (the class docstring): class attributes, which an ablation's subclass switches off
    outcome_bound: bool = True
    residual_noise: bool = True
    explore_until_outcome: bool = True
    imagined_goal_w: bool = True
    improvement_batch_size: int | None = 64
    improvement_coef: float = 1.0

    def __init__(
        self,
        policy: str | type[RFPGPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        buffer_size: int = 1_000_000,  # 1e6
        learning_starts: int = 1000,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float | None = None,
        train_freq: int | tuple[int, str] = 2,
        gradient_steps: int = 1,
        exploration_rate: float | Schedule = 0.1,
        action_noise: ActionNoise | None = None,
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        n_action_samples: int = 16,
        policy_delay: int = 2,
        horizon: int = 5,
        actor_horizon: int = 1,
        predict_with_target: bool | None = None,
        target_batch_size: int = 16,
        random_action_repeat: int | None = None,
        waypoints: bool | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        # Numbers of steps (gradient, env or imagined) and of samples
        for name, value, least in (
            ("policy_delay", policy_delay, 1),
            ("random_action_repeat", 1 if random_action_repeat is None else random_action_repeat, 1),
            ("horizon", horizon, 1),
            ("actor_horizon", actor_horizon, 1),
            ("target_batch_size", target_batch_size, 0),
        ):
            if value < least:
                raise ValueError(f"{name} must be an integer >= {least}, got {value}")
        super().__init__(
            policy,
            env,
            learning_rate,
            buffer_size,
            learning_starts,
            batch_size,
            tau,
            0.99 if gamma is None else gamma,
            train_freq,
            gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            seed=seed,
            sde_support=False,
            supported_action_spaces=(spaces.Box,),
            support_multi_env=True,
        )
        self.exploration_rate = exploration_rate
        self.target_policy_noise = target_policy_noise
        self.target_noise_clip = target_noise_clip
        self.n_action_samples = n_action_samples
        self.policy_delay = policy_delay
        self.horizon = horizon
        self.actor_horizon = actor_horizon
        self.predict_with_target = predict_with_target
        self.target_batch_size = target_batch_size
        # gamma and the holds that the caller leaves unset, from the env's time limit (a loaded model keeps its own)
        self.gamma, self.random_action_repeat, _ = settings_from_time_limit(self.env, gamma, random_action_repeat, verbose)
        self.waypoints = waypoints
        # The waypoint planner's nodes and the time limit that its thresholds are shares of, saved (its graph is not)
        self._waypoint_nodes: np.ndarray | None = None
        self._episode_steps = time_limit(self.env)
        self.observation_statistics: RunningMeanStd | None = None
        # Whether a state with w != 0 (a target or a failure) has been stored, for explore_until_outcome, and a target
        self._outcome_known = False
        self._target_known = False

        if _init_setup_model:
            self._setup_model()

    @staticmethod
    def _wrap_env(env: GymEnv, verbose: int = 0, monitor_wrapper: bool = True) -> VecEnv:
        vec_env = OffPolicyAlgorithm._wrap_env(env, verbose, monitor_wrapper)
        check_observation_space(vec_env.observation_space)
        return vec_env

    def _setup_model(self) -> None:
        vec_normalize = self._vec_normalize_env
        if vec_normalize is not None and vec_normalize.norm_obs:
            # The networks see normalised observations, bounded by clip_obs instead of the space's bounds (on a copy:
            # policy_kwargs is the caller's dict)
            bounds = (-vec_normalize.clip_obs, vec_normalize.clip_obs)
            self.policy_kwargs = {"observation_bounds": bounds, **self.policy_kwargs}
        goal_task = is_goal_space(self.observation_space)
        planned_by_default = self.waypoints is None and goal_task
        self.waypoints = goal_task if self.waypoints is None else self.waypoints
        if self.waypoints and not goal_task:
            raise ValueError("waypoints=True plans towards goals: it needs a goal-conditioned task (Dict observations)")
        self.replay_buffer_class = replay_buffer_class_for(self.observation_space, self.replay_buffer_class)
        # The policy says which actor predicts deterministic actions, and a goal buffer recomputes w of relabelled goals
        # with the env (as SB3's HerReplayBuffer does); the caller's kwargs stay as given
        policy_kwargs, buffer_kwargs = self.policy_kwargs, self.replay_buffer_kwargs
        deployed_target = deploys_target(self.predict_with_target, self._target_known, goal_task)
        self.policy_kwargs = {**policy_kwargs, "predict_with_target": deployed_target}
        if goal_task:
            self.replay_buffer_kwargs = {**buffer_kwargs, "env": self.env}
        super()._setup_model()
        self.policy_kwargs, self.replay_buffer_kwargs = policy_kwargs, buffer_kwargs
        self._create_aliases()
        # The statistics of the observations, from which the networks standardise the coordinates with an infinite bound
        # (a loaded model keeps its own)
        unbounded = self.policy.unbounded.numpy()
        if self.observation_statistics is None and unbounded.any():
            self.observation_statistics = RunningMeanStd(shape=unbounded.shape)
        if self.verbose >= 1:
            print(f"RFPG: {self.policy.describe_observations()}")
            if planned_by_default:
                print(f"RFPG: waypoints towards goals beyond {self.planner.min_distance:.0f} steps")  # type: ignore[union-attr]
            if goal_task and self.predict_with_target is None:
                print("RFPG: deterministic actions come from A-target, the Polyak average of A (a goal-conditioned task)")
        self.exploration_schedule = FloatSchedule(self.exploration_rate)
        self._random_actions = HeldRandomActions(self.action_space, self.random_action_repeat)  # type: ignore[arg-type]
        self.current_exploration_rate = self._exploration_rate()

    def _create_aliases(self) -> None:
        self.actor = self.policy.actor
        self.actor_target = self.policy.actor_target
        self.value_net = self.policy.value_net
        self.value_net_target = self.policy.value_net_target
        self.predictor = self.policy.predictor
        goal_w = self.imagined_goal_w and isinstance(self.replay_buffer, GoalStateQuantityReplayBuffer)
        self.imagination = Imagination(
            self.policy,
            self.gamma,
            self.horizon,
            self.actor_horizon,
            self.n_action_samples,
            self.target_policy_noise,
            self.target_noise_clip,
            state_quantities=self._imagined_state_quantities if goal_w else None,
        )
        self.planner = None
        if self.waypoints:
            self.planner = WaypointPlanner(self.imagination, self._waypoint_nodes, self._episode_steps, in_training=True)
            self.policy.goal_planner = self.planner.goal_planner(has_env=self.env is not None)

    def _imagined_state_quantities(self, states: th.Tensor) -> th.Tensor:
        """w of imagined goal-conditioned states, read by the replay buffer in the env's own units."""
        return self.replay_buffer.imagined_state_quantities(states, env=self._vec_normalize_env)  # type: ignore[union-attr]

    def _exploration_rate(self) -> float:
        """epsilon of Algorithm 1 line 6: the schedule's, or 1 while no w != 0 is known (``explore_until_outcome``)."""
        if self.explore_until_outcome and not self._outcome_known:
            return 1.0
        return self.exploration_schedule(self._current_progress_remaining)

    def _on_step(self) -> None:
        self.current_exploration_rate = self._exploration_rate()
        self.logger.record("rollout/exploration_rate", self.current_exploration_rate)

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        if self.observation_statistics is not None:
            self.observation_statistics.update(self.policy.flatten_observations(new_obs, len(dones)))
        if not self._target_known:
            relabels = isinstance(replay_buffer, GoalStateQuantityReplayBuffer) and replay_buffer.relabels
            outcome, self._target_known = stored_outcomes(infos, dones, relabels)
            self._outcome_known = self._outcome_known or outcome
            goal_task = is_goal_space(self.observation_space)
            deployed_target = deploys_target(self.predict_with_target, self._target_known, goal_task)
            if self.policy.predict_with_target and not deployed_target and self.verbose >= 1:
                print(f"RFPG: a target is stored at step {self.num_timesteps}: deterministic actions come from A now")
            self.policy.predict_with_target = deployed_target

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # Algorithm 1 line 6: epsilon-greedy, each random action held for up to random_action_repeat steps
        held = self._random_actions
        if self.num_timesteps < learning_starts or action_noise is not None or self.policy.goal_planner is not None:
            # The warm-up's actions and the noise draw numbers of their own, and the waypoints keep a state: A's
            # action comes first
            action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
            explore, random_action = held.sample(n_envs, self.current_exploration_rate)
        else:
            # A's action is a function of the observation alone: not computed where every env acts at random
            explore, random_action = held.sample(n_envs, self.current_exploration_rate)
            if explore.all():
                return random_action.copy(), self.policy.scale_action(random_action)
            action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        return held.replace(action, buffer_action, explore, random_action, self.policy.scale_action)

    def _sample_batch(self, batch_size: int) -> "TrainingBatch":
        """
        Algorithm 1 line 8: ``batch_size`` samples (s, a, s', w) from the experience pool, followed by
        ``target_batch_size`` transitions into a target state drawn from all that the buffer holds.
        """
        samples: StateQuantitySamples = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr,assignment]
        into_targets = None
        if self.target_batch_size > 0:
            into_targets = self.replay_buffer.sample_targets(self.target_batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
        if into_targets is not None:
            samples = StateQuantitySamples(*(th.cat(pair) for pair in zip(samples, into_targets, strict=True)))
        return TrainingBatch(samples, batch_size, self.policy.features(samples.observations))

    def _value_targets(self, batch: "TrainingBatch", residuals: th.Tensor | None = None) -> th.Tensor:
        """
        Bootstrapped value targets of the sampled states s (eq. 5 for general states), shape (n_sampled, 1), under
        ``th.no_grad()``.

        :param residuals: P's residuals on the batch, drawn from as imagined next states' noise (``residual_noise``)
        """
        sampled = batch.sampled
        targets = self.imagination.value_targets(sampled.observations, residuals, batch.sampled_features)
        if self.outcome_bound:
            targets = outcome_bounded(targets, sampled.steps_to_outcome, sampled.outcomes, self.gamma)
        # eq. 5: V(s) = gamma * V(next), bounded by the special states' values
        return targets.clamp(-1.0, 1.0)

    def _train_extension(self, sampled: StateQuantitySamples) -> None:
        """A subclass's own updates on the sampled transitions, after G's and before A's; RFPG has none."""

    def _value_loss(self, values: th.Tensor, targets: th.Tensor) -> th.Tensor:
        """
        eq. 6: one mean of the squared errors over the sampled states (general states, regressed to their
        bootstrapped targets) and the special next states of the batch (regressed to their own w).

        :param values: G of every value network, shape (n_states, n_values)
        :param targets: shape (n_states, 1)
        """
        return F.mse_loss(values, targets.expand_as(values))

    def _actor_loss(
        self, observations: th.Tensor, residuals: th.Tensor | None = None, features: th.Tensor | None = None
    ) -> th.Tensor:
        """
        eq. 4, -G(P(s, A(s))) averaged over the states (the gradient flows through P and G into A), plus the
        policy-improvement term that pulls A(s) towards the best of ``n_action_samples`` random actions where
        G(P(s, .)) rates it higher.

        :param features: the features of ``observations`` (``RFPGPolicy.features``), None: extracted by each network
        """
        policy_actions = self.actor(observations, features)
        action_values = self.imagination.policy_value(observations, policy_actions, self.value_net, residuals, features)
        actor_loss = -action_values.mean()
        if self.n_action_samples > 0:
            n_improved = self.improvement_batch_size or len(observations)
            with th.no_grad():
                improvement_actions, improvement_values = self.imagination.best_sampled_actions(
                    observations[:n_improved], self.value_net, None if features is None else features[:n_improved]
                )
            better = (improvement_values > action_values[:n_improved].detach()).float()
            distances = ((policy_actions[:n_improved] - improvement_actions) ** 2).sum(dim=1, keepdim=True)
            actor_loss = actor_loss + self.improvement_coef * (better * distances).mean()
        return actor_loss

    def _prepare_networks(self) -> None:
        """Before the gradient steps: the standardisation, P's scale of changes (``standardize_deltas``), the waypoints."""
        if self.observation_statistics is not None:
            self.policy.standardize_unbounded(self.observation_statistics)
        if self._n_updates == 0 and self.predictor.delta_scale is not None:
            fitted = self.replay_buffer.sample(min(self.replay_buffer.size(), 10_000), env=self._vec_normalize_env)  # type: ignore[union-attr]
            self.predictor.fit_delta_scale(fitted.observations, fitted.next_observations)
        if self.planner is not None:
            self._waypoint_nodes = self.planner.update(self.replay_buffer, self._vec_normalize_env)  # type: ignore[arg-type]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if isinstance(self.replay_buffer, GoalStateQuantityReplayBuffer) and not self.replay_buffer.has_complete_episode:
            # Goals are relabelled within complete episodes: the gradient steps wait for the first one to end (an
            # episode longer than learning_starts, or a model loaded without its replay buffer)
            return
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        self._update_learning_rate([network.optimizer for network in self.policy.trained_networks])

        self._prepare_networks()
        prediction_losses, special_losses, value_losses, actor_losses = [], [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            # Algorithm 1 line 8: n samples (s, a, s', w) from the experience pool, and the extra target transitions
            batch = self._sample_batch(batch_size)
            sampled, special = batch.sampled, batch.special

            # Line 11, eq. 7: optimize the prediction network P, and with horizon > 1 its end-of-episode model Ŵ
            prediction_loss, special_loss, model_residuals = self.predictor.loss(
                batch.samples.observations,
                batch.samples.actions,
                batch.samples.next_observations,
                special.float() if self.horizon > 1 else None,
                n_predicted=batch.n_sampled,
                features=batch.features,
            )
            if special_loss is not None:
                special_losses.append(special_loss.item())
                prediction_loss = prediction_loss + special_loss
            prediction_losses.append(prediction_loss.item())
            self.predictor.optimizer.zero_grad()
            prediction_loss.backward()
            self.predictor.optimizer.step()
            # P's errors on the batch: samples of the env's noise around the mean next state that P predicts
            residuals = model_residuals if self.residual_noise else None

            with th.no_grad():
                # eq. 5: general states are regressed to gamma * G-target(p), special states to their own w
                value_targets = self._value_targets(batch, residuals)

            # Line 9, eq. 6: optimize the value network G on the sampled states and the batch's special next states
            special_rows = special.squeeze(1)
            values = self.value_net(*batch.regressed_states(special_rows, self.policy.features))
            value_loss = self._value_loss(values, th.cat([value_targets, batch.samples.state_quantities[special_rows]]))
            value_losses.append(value_loss.item())
            self.value_net.optimizer.zero_grad()
            value_loss.backward()
            self.value_net.optimizer.step()

            # What a subclass learns from the same transitions (novelty exploration's networks)
            self._train_extension(sampled)

            # Delayed policy updates (policy_delay=1: every step, as in Algorithm 1)
            if self._n_updates % self.policy_delay == 0:
                # Line 10, eq. 4: optimize the action network A; only A's parameters receive the gradient
                actor_loss = self._actor_loss(sampled.observations, residuals, batch.sampled_features)
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward(inputs=list(self.actor.parameters()))
                self.actor.optimizer.step()

                # Line 12: soft update of G-target and A-target
                polyak_update(self.value_net.parameters(), self.value_net_target.parameters(), self.tau)
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/prediction_loss", np.mean(prediction_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        if len(special_losses) > 0:
            self.logger.record("train/special_loss", np.mean(special_losses))
        if len(actor_losses) > 0:
            self.logger.record("train/actor_loss", np.mean(actor_losses))

    def learn(
        self: SelfRFPG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "RFPG",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRFPG:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfRFPG],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs,
    ) -> SelfRFPG:
        check_model_file(path, cls.policy_aliases["MlpPolicy"].__module__)
        with network_shapes_checked(path):
            return super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        super().set_env(env, force_reset=force_reset)
        if isinstance(self.replay_buffer, GoalStateQuantityReplayBuffer):
            self.replay_buffer.set_env(self.env)  # type: ignore[arg-type]
        if self.planner is not None:
            self.policy.goal_planner = self.planner.goal_planner(has_env=True)

    def load_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        super().load_replay_buffer(path, truncate_last_traj)
        if isinstance(self.replay_buffer, GoalStateQuantityReplayBuffer) and self.env is not None:
            self.replay_buffer.set_env(self.env)

    def _excluded_save_params(self) -> list[str]:
        networks = ["actor", "actor_target", "value_net", "value_net_target", "predictor", "imagination", "planner"]
        return [*super()._excluded_save_params(), *networks]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "actor.optimizer", "value_net.optimizer", "predictor.optimizer"], []
