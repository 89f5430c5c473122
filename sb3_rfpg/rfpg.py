import io
import json
import pathlib
import zipfile
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, polyak_update
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_rfpg.buffers import StateQuantityReplayBuffer, StateQuantitySamples, read_state_quantities
from sb3_rfpg.policies import (
    Actor,
    FourierFeaturesExtractor,
    MlpPolicy,
    PredictionNet,
    RFPGPolicy,
    ValueNet,
    check_box_observation_space,
)

SelfRFPG = TypeVar("SelfRFPG", bound="RFPG")

VALUE_TARGETS = ("predicted", "best", "sampled")
# Settings that a model saved before they existed goes on training with: what its version did
SETTINGS_BEFORE = {"outcome_bound": False, "residual_noise": False, "explore_until_outcome": False}


def check_model_file(path: str | pathlib.Path | io.BufferedIOBase) -> dict[str, Any] | None:
    """
    Read the ``data`` member of a saved model and raise a ``ValueError`` that says what to do when it cannot be
    an RFPG model: a damaged file, or a model of another algorithm. Reads the file only.

    :param path: what ``RFPG.load`` was given
    :return: the ``data`` member as JSON (its objects serialised), or None where SB3's load is left to say what is wrong
    """
    if isinstance(path, (str, pathlib.Path)):
        path = pathlib.Path(path)
        if not path.exists() and path.with_suffix(".zip").exists():
            path = path.with_suffix(".zip")
        if not path.is_file():
            return None  # SB3's load names a missing file
    name = path if isinstance(path, pathlib.Path) else "the saved model"
    position = None if isinstance(path, pathlib.Path) else path.tell()
    try:
        with zipfile.ZipFile(path) as archive:
            if "data" not in archive.namelist():
                raise ValueError(
                    f"{name} is damaged: it has no 'data' member, as a file cut short in a copy or a download has. "
                    "Save or copy the model again."
                )
            data = json.loads(archive.read("data"))
    except zipfile.BadZipFile as error:
        raise ValueError(
            f"{name} wasn't a zip-file: it is damaged (a model file cut short, say) or not a model that save() wrote. "
            "Save or copy the model again."
        ) from error
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None  # SB3's load raises its own error for a garbled data member
    finally:
        if position is not None:
            path.seek(position)  # type: ignore[union-attr]
    policy_class = data.get("policy_class")
    module = policy_class.get("__module__", "") if isinstance(policy_class, dict) else ""
    if module and not module.startswith("sb3_rfpg"):
        if module == "stable_baselines3.td3.policies":
            # SB3's DDPG is TD3 with every step delayed by one and no target noise clipping
            algorithm = "DDPG" if data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0.0 else "TD3"
            hint = f"a {algorithm} model: stable_baselines3.{algorithm}.load reads it"
        else:
            hint = f"the model of another algorithm, whose policy comes from {module}: load it with that algorithm's load"
        raise ValueError(f"{name} is not an RFPG model. It holds {hint}.")
    return data


class RFPG(OffPolicyAlgorithm):
    """
    Reward-Free Policy Gradient (RFPG)
    Paper: "Reward-Free Reinforcement Learning Algorithm Using Prediction Network", Yu, Feng and Liu.

    RFPG reads no reward. The environment reports the state quantity w of eq. 3 in ``info["state_quantity"]``
    (+1 for a target state, -1 for a failure state, 0 otherwise). Three networks learn from it: the prediction
    network P(s, a) -> s' (eq. 7), the state-value network G(s) (eq. 5 and 6) and the action network A(s),
    trained to maximise G(P(s, A(s))) (eq. 4). A and G have soft-updated targets (Algorithm 1, line 12).
    ``docs/algorithm.md`` maps every equation and line of Algorithm 1 to this file and states each reading
    of the paper, with the measurements behind it.

    :param policy: The policy model to use (MlpPolicy)
    :param env: The environment to learn from (if registered in Gym, can be str). It must report
        ``info["state_quantity"]`` on every step.
    :param learning_rate: learning rate for the Adam optimizers of A, G and P;
        it can be a function of the current progress remaining (from 1 to 0)
    :param buffer_size: size of the replay buffer (the paper's experience pool R)
    :param learning_starts: how many steps of uniformly random actions to collect before learning starts
    :param batch_size: Minibatch size n of each gradient update (Algorithm 1, line 8)
    :param tau: the soft update coefficient of A-target and G-target (Algorithm 1, line 12)
    :param gamma: the discount ("attenuation coefficient") of eq. 5; 0.99, so that a goal 70 steps away is still
        worth about half its w (docs/algorithm.md, "Version 0.6")
    :param train_freq: Update the model every ``train_freq`` steps. Alternatively pass a tuple of frequency and unit
        like ``(5, "step")`` or ``(2, "episode")``. The default 2 (one gradient step per two env steps) takes about
        half the time per env step of 1 and ends every benchmark task as well (docs/algorithm.md, "Version 0.8");
        1 gets there in fewer env steps
    :param gradient_steps: How many gradient steps to do after each rollout (see ``train_freq``).
        Set to ``-1`` means to do as many gradient steps as steps done in the environment during the rollout.
    :param exploration_rate: epsilon of the epsilon-greedy exploration (Algorithm 1, line 6): the probability of
        a uniformly random action instead of the action network's. A float, or a schedule of the progress
        remaining (from 1 to 0).
    :param random_action_repeat: the longest that epsilon-greedy's random action is held: each random action lasts
        a duration drawn from a zeta distribution (exponent 2) capped at this many steps, temporally-extended
        epsilon-greedy (Dabney et al., 2021); 1 is plain epsilon-greedy, a new random action at every step
    :param action_noise: optional action noise added to the action network's action (when it is taken)
    :param value_target: the bootstrapped value target of a general state s (eq. 6): ``"predicted"`` uses
        gamma * G-target(P(s, A-target(s))), the paper's reading; ``"best"`` the larger of that and
        gamma * G-target(P(s, a)) for the best of ``n_action_samples`` random actions a (a value-iteration step);
        ``"sampled"`` uses gamma * G-target(s') with the sampled next state s' (TD(0) on the behaviour data)
    :param target_policy_noise: Standard deviation of the Gaussian noise on A-target's action inside the
        value target (target policy smoothing, as in TD3); 0 disables it
    :param target_noise_clip: Limit for absolute value of the target policy smoothing noise
    :param n_action_samples: number of uniformly random actions compared with A(s) under G(P(s, .)) in the
        policy-improvement term of the actor loss (and in the ``"best"`` value target): where G is flat and eq. 4 has
        no gradient, the term still pulls A(s) towards the best of them when it beats A(s). 0 disables the term: the
        actor loss is eq. 4 alone
    :param improvement_coef: weight of the policy-improvement term
    :param improvement_batch_size: number of the batch's states that the policy-improvement term samples actions
        for (the first ones: the batch is drawn at random), which bounds its cost; None uses the whole batch
    :param policy_delay: the action network and both targets are updated once every ``policy_delay`` gradient
        steps, P and G at every step (TD3's delayed policy updates); 1 updates all at every step, as Algorithm 1
        does. The default 2 learns as well (docs/algorithm.md) and takes a fifth less time per gradient step
    :param horizon: number of steps H that the value target of a general state imagines through P and A-target
        before it bootstraps from G-target (model-based value expansion); imagined episodes end where the
        prediction network's learned end-of-episode model Ŵ says so. 1 is the one-step target of eq. 5
    :param target_batch_size: number of transitions into a target state (w = +1), drawn from all that the buffer
        holds, added to each batch's special states: the value loss (eq. 6) and P's Ŵ then see the rarest states
        at every step, not only in the few batches that happen to hold one; 0 disables it
    :param outcome_bound: raise each value target to at least what the stored episode got from the state,
        gamma^k * w(s_k) where s_k is the special state that ended it (optimality tightening, He et al. 2017;
        self-imitation, Oh et al. 2018): a target's value reaches every state of a stored path to it at once
        (docs/algorithm.md, "Version 0.5")
    :param residual_noise: add to each next state that P predicts, in the imagined value targets and in eq. 4's
        G(P(s, A(s))), the residual s' - P(s, a) of a random transition of the batch: P predicts the mean next
        state, and G at the mean next state overrates a state beside a hole that a slip falls into (Jensen's gap);
        a residual drawn from the batch is a sample of the env's own noise (a residual bootstrap), so the targets
        average G over next states instead (docs/algorithm.md, "Version 0.6"). False: P's mean, as the paper reads
    :param explore_until_outcome: act with epsilon = 1 (every action random, held as ``random_action_repeat`` says)
        until the first state with w != 0 is stored: before that every w is 0, G has nothing to rate and eq. 4's
        gradient only follows the networks' initialisation, which steers A to wherever that happens to peak instead
        of exploring (a car parked in MountainCar's valley). ``exploration_rate`` applies from then on
        (docs/algorithm.md, "Version 0.7")
    :param replay_buffer_class: Replay buffer class to use; it must store the state quantity
        (a subclass of ``StateQuantityReplayBuffer``, the default)
    :param replay_buffer_kwargs: Keyword arguments to pass to the replay buffer on creation
    :param optimize_memory_usage: Enable a memory efficient variant of the replay buffer
        at a cost of more complexity.
    :param stats_window_size: Window size for the rollout logging, specifying the number of episodes to average
        the reported success rate, mean episode length, and mean reward over
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments to be passed to the policy on creation, e.g. ``net_arch``; unless it
        names a ``features_extractor_class``, every network sees ``FourierFeaturesExtractor`` features of the
        observation (sines and cosines at 4 octaves, sharper value edges: docs/algorithm.md, "Version 0.5");
        ``BoxNormalizeExtractor`` is the observation mapped to [-1, 1] alone, as before 0.6
    :param verbose: Verbosity level: 0 for no output, 1 for info messages (such as device or wrappers used), 2 for
        debug messages
    :param seed: Seed for the pseudo random generators
    :param device: Device (cpu, cuda, ...) on which the code should be run.
        Setting it to auto, the code will be run on the GPU if possible.
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
    }
    policy: RFPGPolicy
    actor: Actor
    actor_target: Actor
    value_net: ValueNet
    value_net_target: ValueNet
    predictor: PredictionNet

    def __init__(
        self,
        policy: str | type[RFPGPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        buffer_size: int = 1_000_000,  # 1e6
        learning_starts: int = 1000,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 2,
        gradient_steps: int = 1,
        exploration_rate: float | Schedule = 0.1,
        action_noise: ActionNoise | None = None,
        value_target: str = "predicted",
        target_policy_noise: float = 0.2,
        target_noise_clip: float = 0.5,
        n_action_samples: int = 16,
        improvement_coef: float = 1.0,
        improvement_batch_size: int | None = 64,
        policy_delay: int = 2,
        horizon: int = 5,
        target_batch_size: int = 16,
        random_action_repeat: int = 100,
        outcome_bound: bool = True,
        residual_noise: bool = True,
        explore_until_outcome: bool = True,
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
        if replay_buffer_class is None:
            replay_buffer_class = StateQuantityReplayBuffer
        if not issubclass(replay_buffer_class, StateQuantityReplayBuffer):
            raise ValueError(
                f"RFPG learns from the state quantity, not the reward: replay_buffer_class must be a subclass of "
                f"sb3_rfpg.StateQuantityReplayBuffer, got {replay_buffer_class.__name__}"
            )
        if value_target not in VALUE_TARGETS:
            raise ValueError(f"value_target must be one of {VALUE_TARGETS}, got {value_target!r}")
        if policy_delay < 1:
            raise ValueError(f"policy_delay must be a positive number of gradient steps, got {policy_delay}")
        if random_action_repeat < 1:
            raise ValueError(f"random_action_repeat must be a positive number of steps, got {random_action_repeat}")
        if target_batch_size < 0:
            raise ValueError(f"target_batch_size must be a number of samples >= 0, got {target_batch_size}")
        if horizon < 1:
            raise ValueError(f"horizon must be a positive number of imagined steps, got {horizon}")
        if value_target == "sampled" and horizon > 1:
            raise ValueError("value_target='sampled' bootstraps from the sampled s' and imagines nothing: use horizon=1")
        if improvement_batch_size is not None and improvement_batch_size < 1:
            raise ValueError(f"improvement_batch_size must be a number of states >= 1 or None, got {improvement_batch_size}")
        if value_target == "best" and n_action_samples < 1:
            raise ValueError("value_target='best' compares sampled actions: set n_action_samples >= 1")
        # Every network sees Fourier features of the observation unless the caller picks an extractor (a new dict:
        # policy_kwargs is the caller's). A model saved by 0.5 or older has no such entry and loads with the
        # policy's own default, BoxNormalizeExtractor, as it was trained
        policy_kwargs = {"features_extractor_class": FourierFeaturesExtractor, **(policy_kwargs or {})}
        super().__init__(
            policy,
            env,
            learning_rate,
            buffer_size,
            learning_starts,
            batch_size,
            tau,
            gamma,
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
        self.value_target = value_target
        self.target_policy_noise = target_policy_noise
        self.target_noise_clip = target_noise_clip
        self.n_action_samples = n_action_samples
        self.improvement_coef = improvement_coef
        self.improvement_batch_size = improvement_batch_size
        self.policy_delay = policy_delay
        self.horizon = horizon
        self.target_batch_size = target_batch_size
        self.random_action_repeat = random_action_repeat
        self.outcome_bound = outcome_bound
        self.residual_noise = residual_noise
        self.explore_until_outcome = explore_until_outcome
        # Whether a state with w != 0 (a target or a failure) has been stored, for explore_until_outcome
        self._outcome_known = False
        # The random action each env holds, and for how many more steps
        self._repeats_left = np.zeros(0, dtype=np.int64)
        self._repeated_action = np.zeros(0)

        if _init_setup_model:
            self._setup_model()

    @staticmethod
    def _wrap_env(env: GymEnv, verbose: int = 0, monitor_wrapper: bool = True) -> VecEnv:
        vec_env = OffPolicyAlgorithm._wrap_env(env, verbose, monitor_wrapper)
        check_box_observation_space(vec_env.observation_space)
        return vec_env

    def _setup_model(self) -> None:
        vec_normalize = self._vec_normalize_env
        if vec_normalize is not None and vec_normalize.norm_obs:
            # The networks see normalised observations, bounded by clip_obs instead of the space's bounds (on a copy:
            # policy_kwargs is the caller's dict)
            bounds = (-vec_normalize.clip_obs, vec_normalize.clip_obs)
            self.policy_kwargs = {"observation_bounds": bounds, **self.policy_kwargs}
        super()._setup_model()
        self._create_aliases()
        self.exploration_schedule = FloatSchedule(self.exploration_rate)
        self.current_exploration_rate = self._exploration_rate()

    def _create_aliases(self) -> None:
        self.actor = self.policy.actor
        self.actor_target = self.policy.actor_target
        self.value_net = self.policy.value_net
        self.value_net_target = self.policy.value_net_target
        self.predictor = self.policy.predictor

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
        if not self._outcome_known:
            self._outcome_known = bool((read_state_quantities(infos) != 0).any())

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        # Algorithm 1 line 6: epsilon-greedy. With probability epsilon, a uniformly random action per env, held for
        # a duration drawn from a zeta distribution up to random_action_repeat steps (1: every step, plain epsilon-greedy)
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        if len(self._repeats_left) != n_envs:
            self._repeats_left = np.zeros(n_envs, dtype=np.int64)
            self._repeated_action = np.zeros((n_envs, get_action_dim(self.action_space)), dtype=self.action_space.dtype)
        start = (self._repeats_left == 0) & (np.random.random(n_envs) < self.current_exploration_rate)
        if start.any():
            self._repeated_action[start] = np.array([self.action_space.sample() for _ in range(int(start.sum()))])
            durations = np.random.zipf(2.0, size=int(start.sum())) if self.random_action_repeat > 1 else 1
            self._repeats_left[start] = np.minimum(durations, self.random_action_repeat)
        explore = self._repeats_left > 0
        if explore.any():
            action = np.where(explore[:, None], self._repeated_action, action)
            buffer_action = np.where(explore[:, None], self.policy.scale_action(self._repeated_action), buffer_action)
            self._repeats_left[explore] -= 1
        return action, buffer_action

    def _value_targets(self, replay_data: StateQuantitySamples, residuals: th.Tensor | None = None) -> th.Tensor:
        """
        Bootstrapped value targets of the sampled states s (eq. 5 for general states), shape (batch, 1).

        Must be called under ``th.no_grad()``.

        :param residuals: P's residuals on a batch, drawn from as imagined next states' noise (``residual_noise``)
        """
        if self.value_target in ("predicted", "best"):
            targets = self._imagined_targets(replay_data.observations, residuals)
            if self.value_target == "best":
                _, sampled_values = self._best_sampled_actions(replay_data.observations, self.value_net_target)
                targets = th.maximum(targets, self.gamma * sampled_values)
        else:
            # TD(0) on the sampled transition: a special next state contributes its own w
            next_values = self.value_net_target(replay_data.next_observations).min(dim=1, keepdim=True).values
            targets = th.where(self._special_mask(replay_data), replay_data.state_quantities, self.gamma * next_values)
        if self.outcome_bound:
            # What the stored segment got from s, gamma^k * w(s_k) at the special state s_k that ended it: the value of
            # s is at least that (the behaviour policy reached s_k from s), which carries a target's value back along
            # every stored path to it at once, not H steps per update
            known = replay_data.steps_to_outcome > 0
            achieved = th.pow(self.gamma, replay_data.steps_to_outcome.float()) * replay_data.outcomes
            targets = th.where(known, th.maximum(targets, achieved), targets)
        # eq. 5: V(s) = gamma * V(next), bounded by the special states' values
        return targets.clamp(-1.0, 1.0)

    def _target_actions(self, observations: th.Tensor) -> th.Tensor:
        """A-target's action with clipped Gaussian noise (target policy smoothing), shape (batch, action_dim)."""
        actions = self.actor_target(observations)
        if self.target_policy_noise > 0:
            noise = th.randn_like(actions) * self.target_policy_noise
            actions = (actions + noise.clamp(-self.target_noise_clip, self.target_noise_clip)).clamp(-1, 1)
        return actions

    @staticmethod
    def _draw(residuals: th.Tensor | None, n: int) -> th.Tensor | None:
        """``n`` rows of ``residuals`` drawn with replacement (None: no noise)."""
        if residuals is None:
            return None
        return residuals[th.randint(len(residuals), (n,), device=residuals.device)]

    def _imagined_targets(self, observations: th.Tensor, residuals: th.Tensor | None = None) -> th.Tensor:
        """
        eq. 5 unrolled ``horizon`` steps through P and A-target, shape (batch, 1).

        From s_0 = s, s_{k+1} = P(s_k, A-target(s_k) + clipped noise), plus a residual drawn from ``residuals``
        (P's errors on a batch, in its normalised delta units) at every step when they are given. Each imagined step
        ends the episode with the probability q_k that P's learned Ŵ gives it; an episode that ends at s_{k+1} is worth
        G-target(s_{k+1}) there, which eq. 5 regresses to W(s_{k+1}), and one that lasts H steps G-target(s_H)::

            V(s) = sum_{k < H-1} gamma^(k+1) * prod_{j<k} (1 - q_j) * q_k * G'(s_{k+1})
                   + gamma^H * prod_{j<H-1} (1 - q_j) * G'(s_H)

        A spurious end (q_k > 0 at a general state) only shortens the horizon there: G'(s_{k+1}) is still a valid
        bootstrap. ``horizon=1`` is gamma * G-target(P(s, A-target(s))), the one-step reading of eq. 5.
        """
        obs = observations
        imagined, special_probs = [], []
        n = len(observations)
        for _ in range(self.horizon - 1):
            obs, special_prob = self.predictor.imagine(obs, self._target_actions(obs), self._draw(residuals, n))
            imagined.append(obs)
            special_probs.append(special_prob)
        imagined.append(self.predictor(obs, self._target_actions(obs), self._draw(residuals, n)))
        # G-target of every imagined state in one batched pass: (horizon, batch, 1)
        values = self.value_net_target(th.cat(imagined)).min(dim=1, keepdim=True).values.reshape(self.horizon, -1, 1)
        # Probability that the imagined episode ends at step k+1: (1 - q_0) ... (1 - q_{k-1}) q_k, the last step gets the rest
        ends = th.ones_like(values)
        if self.horizon > 1:
            q = th.stack(special_probs)  # (horizon - 1, batch, 1)
            continuing = th.cumprod(1.0 - q, dim=0)
            ends[0] = q[0]
            ends[1:-1] = continuing[:-1] * q[1:]
            ends[-1] = continuing[-1]
        discounts = self.gamma ** th.arange(1, self.horizon + 1, device=self.device, dtype=values.dtype)
        return (discounts.reshape(-1, 1, 1) * ends * values).sum(dim=0)

    def _target_transitions(self) -> StateQuantitySamples | None:
        """``target_batch_size`` transitions into a target state, drawn from all that the buffer holds (None if none)."""
        if self.target_batch_size == 0:
            return None
        return self.replay_buffer.sample_targets(self.target_batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]

    @staticmethod
    def _special_mask(replay_data: StateQuantitySamples) -> th.Tensor:
        """Next states whose value is their own w: terminal states and targets or failures (w != 0), (batch, 1)."""
        return (replay_data.dones > 0) | (replay_data.state_quantities != 0)

    def _best_sampled_actions(self, observations: th.Tensor, value_net: ValueNet) -> tuple[th.Tensor, th.Tensor]:
        """
        The best of ``n_action_samples`` uniformly random actions under G(P(s, .)) and its value, shapes
        (batch, action_dim) and (batch, 1). Must be called under ``th.no_grad()``.
        """
        batch_size, n_samples = observations.shape[0], self.n_action_samples
        candidates = th.rand((batch_size, n_samples, get_action_dim(self.action_space)), device=self.device) * 2 - 1
        repeated_obs = observations.repeat_interleave(n_samples, dim=0)
        values = value_net(self.predictor(repeated_obs, candidates.reshape(batch_size * n_samples, -1)))
        values = values.min(dim=1).values.reshape(batch_size, n_samples)
        best_values, best_idx = values.max(dim=1, keepdim=True)
        return candidates[th.arange(batch_size), best_idx.squeeze(1)], best_values

    def _value_loss(self, values: th.Tensor, targets: th.Tensor, n_general: int) -> th.Tensor:
        """
        eq. 6: one mean of the squared errors over the sampled states (general states, regressed to their
        bootstrapped targets) and the special next states in the batch (regressed to their own w).

        :param values: G of every value network, shape (n_general + n_special, n_values)
        :param targets: shape (n_general + n_special, 1)
        :param n_general: number of general states, the first rows
        """
        return F.mse_loss(values, targets.expand_as(values))

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.value_net.optimizer, self.predictor.optimizer])

        prediction_losses, special_losses, value_losses, actor_losses = [], [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            # Algorithm 1 line 8: take n samples (s, a, s', w) from the experience pool, and the extra target transitions
            replay_data: StateQuantitySamples = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr,assignment]
            observations, actions = replay_data.observations, replay_data.actions
            special = self._special_mask(replay_data)  # (batch, 1)
            # The special states of eq. 6: the batch's special next states and the target transitions
            special_next_obs = replay_data.next_observations[special.squeeze(1)]
            special_w = replay_data.state_quantities[special.squeeze(1)]
            model_obs, model_actions, special_labels = observations, actions, special.float()
            into_targets = self._target_transitions()
            if into_targets is not None:
                special_next_obs = th.cat([special_next_obs, into_targets.next_observations])
                special_w = th.cat([special_w, into_targets.state_quantities])
                model_obs = th.cat([observations, into_targets.observations])
                model_actions = th.cat([actions, into_targets.actions])
                special_labels = th.cat([special_labels, th.ones_like(into_targets.state_quantities)])

            # Optimize the prediction network P, line 11, eq. 7: (s' - P(s, a))^2 over the batch, in normalised delta
            # units, and with horizon > 1 its end-of-episode model Ŵ(s, a) on the batch and the target transitions
            if self.horizon > 1:
                predicted_delta, special_logits = self.predictor.predict(model_obs, model_actions)
                predicted_delta = predicted_delta[:batch_size]
            else:
                predicted_delta = self.predictor.predict_delta(observations, actions)
            delta_target = self.predictor.delta_target(observations, replay_data.next_observations)
            prediction_loss = F.mse_loss(predicted_delta, delta_target)
            # P's errors on the batch: samples of the env's noise around the mean next state that P predicts
            residuals = (delta_target - predicted_delta).detach() if self.residual_noise else None
            if self.horizon > 1:
                # Balanced: special steps are rare, and a spurious end costs the value target little (_imagined_targets)
                n_special = special_labels.sum()
                pos_weight = (len(special_labels) - n_special) / n_special.clamp(min=1.0)
                special_loss = F.binary_cross_entropy_with_logits(special_logits, special_labels, pos_weight=pos_weight)
                special_losses.append(special_loss.item())
                prediction_loss = prediction_loss + special_loss
            prediction_losses.append(prediction_loss.item())
            self.predictor.optimizer.zero_grad()
            prediction_loss.backward()
            self.predictor.optimizer.step()

            with th.no_grad():
                # eq. 5: general states are regressed to gamma * G-target(p), special states to their own w
                value_targets = self._value_targets(replay_data, residuals)  # (batch, 1)

            # Optimize the value network G, line 9, eq. 6: (target - G)^2 for every value network
            values = self.value_net(th.cat([observations, special_next_obs]))
            targets = th.cat([value_targets, special_w])
            value_loss = self._value_loss(values, targets, n_general=batch_size)
            value_losses.append(value_loss.item())
            self.value_net.optimizer.zero_grad()
            value_loss.backward()
            self.value_net.optimizer.step()

            # Delayed policy updates (policy_delay=1: every step, as in Algorithm 1)
            if self._n_updates % self.policy_delay == 0:
                # Optimize the action network A, line 10, eq. 4: -G(P(s, A(s))); the gradient flows through P and G,
                # but only A's parameters receive it
                policy_actions = self.actor(observations)
                predicted_next = self.predictor(observations, policy_actions, self._draw(residuals, batch_size))
                action_values = self.value_net(predicted_next).min(dim=1, keepdim=True).values
                actor_loss = -action_values.mean()
                if self.n_action_samples > 0:
                    # Policy improvement: pull A(s) towards a sampled action that G(P(s, .)) rates higher
                    n_improved = self.improvement_batch_size or batch_size
                    with th.no_grad():
                        improvement_actions, improvement_values = self._best_sampled_actions(
                            observations[:n_improved], self.value_net
                        )
                    better = (improvement_values > action_values[:n_improved].detach()).float()
                    distances = ((policy_actions[:n_improved] - improvement_actions) ** 2).sum(dim=1, keepdim=True)
                    improvement_loss = (better * distances).mean()
                    actor_loss = actor_loss + self.improvement_coef * improvement_loss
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
        data = check_model_file(path)
        model = super().load(
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )
        # A model of an older version goes on learning as it did, not with the defaults that came later
        if data is not None:
            for name, value in SETTINGS_BEFORE.items():
                if name not in data and name not in kwargs:
                    setattr(model, name, value)
            model.current_exploration_rate = model._exploration_rate()
        return model

    def set_parameters(
        self,
        load_path_or_dict: str | dict[str, Any],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        try:
            super().set_parameters(load_path_or_dict, exact_match=exact_match, device=device)
        except RuntimeError as error:
            if "predictor.special_net" not in str(error):
                raise
            # A RuntimeError, as load_state_dict's: SB3's load() reads a ValueError as a DQN file of SB3 < 2.4
            raise RuntimeError(
                "These parameters were saved by sb3-rfpg 0.2 or older, whose prediction network has no end-of-episode "
                "model (predictor.special_net, new in 0.3 for horizon > 1). Load the model with the version that saved "
                "it (pip install 'sb3-rfpg<0.3'), or train it again with this one."
            ) from error

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "actor", "actor_target", "value_net", "value_net_target", "predictor"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts = ["policy", "actor.optimizer", "value_net.optimizer", "predictor.optimizer"]
        return state_dicts, []
