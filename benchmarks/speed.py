"""Time per env step and per gradient step of RFPG against the benchmark's baselines, all in one process.

The baselines are SB3's DDPG, TD3 and SAC, sb3-contrib's TQC and CrossQ, and SAC, TQC, DDPG and TD3 with SB3's
``HerReplayBuffer`` on the goal-conditioned lake, where RFPG relabels goals with its own buffer. Every algorithm gets
the same networks (``net_arch=[64, 64]``) and batch size (256), and its own defaults otherwise (``gradient_steps=1``
and ``train_freq=1``, one gradient step per env step, for the baselines; ``train_freq=2``, one per two env steps, for
RFPG; unless a row says otherwise), on the 4x4 lake (its goal-conditioned variant for HER and for relabelled goals, as
the suites' configs) from random starts, or on a goal task of its own (``--env FetchReach-v4``, where RFPG reads w
from ``GoalStateQuantityWrapper``), with one torch thread. After a warm-up of random steps that fills the replay
buffer (``learning_starts``), each round times, for every algorithm in turn:

- an env step: ``learn()`` over ``--env-steps`` steps, each an action, an env step and its share of the gradient steps;
- a gradient step: ``train()`` alone over ``--gradient-steps`` steps (TD3 updates its actor every second one);
- a decision: ``predict(deterministic=True)`` for one observation, ``--decisions`` times; where the model plans with
  waypoints, also one build of its waypoint graph.

The rounds interleave the algorithms, so that a change of the machine's load hits them alike; the table gives the
median over rounds and the ratios RFPG / other (``--reference``: another row / other). Writes
``benchmarks/results/speed.md``::

    python -m benchmarks.speed --rounds 3 --env-steps 1000 --gradient-steps 1000 --decisions 200
    python -m benchmarks.speed --algos 'RFPG (relabelled goals)' "RFPG (relabelled goals, FetchReach's settings)" \\
        'SAC + HER' 'TQC + HER' --reference 'RFPG (relabelled goals)' --output benchmarks/results/speed_goals.md
    python -m benchmarks.speed --env FetchReach-v4 --algos 'RFPG (relabelled goals)' 'SAC + HER' 'TQC + HER' \\
        --reference 'RFPG (relabelled goals)' --output benchmarks/results/speed_fetch_reach.md
    python -m benchmarks.speed --algos 'RFPG' 'RFPG (novelty_coef=1)' 'RFPG (novelty_coef=1, disagreement)' 'DDPG' \\
        --output benchmarks/results/speed_novelty.md
"""

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import TQC, CrossQ
from stable_baselines3 import DDPG, SAC, TD3, HerReplayBuffer
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from benchmarks import zoo  # noqa: F401  (registers Gymnasium-Robotics' goal tasks)
from benchmarks.readings import AblatedRFPG
from benchmarks.studies.ablation import variant_kwargs
from benchmarks.suite.registry import GOAL_LAKES
from sb3_rfpg import RFPG, GoalStateQuantityWrapper
from sb3_rfpg.features import BoxNormalizeExtractor
from sb3_rfpg.novelty import NoveltyRFPG

NOISE = {"action_noise": NormalActionNoise(mean=np.zeros(2), sigma=0.1 * np.ones(2))}
# Hindsight experience replay as the suites' her variants: the 'future' strategy with 4 sampled goals
HER = {
    "replay_buffer_class": HerReplayBuffer,
    "replay_buffer_kwargs": {"goal_selection_strategy": "future", "n_sampled_goal": 4},
}
# On the goal-conditioned lake with MultiInputPolicy (the HER rows' env): RFPG's own relabelling buffer,
# GoalStateQuantityReplayBuffer, the default for Dict observations
GOAL_ENV = {"goal_env": True}
# Each entry: the algorithm and its keyword arguments on top of the shared ones
ALGOS: dict[str, tuple[type[OffPolicyAlgorithm], dict]] = {
    "RFPG": (RFPG, {}),
    # Actions towards far goals head for a waypoint of a graph over stored states (sb3_rfpg.waypoints), in training on a
    # graph built again every 1,000 env steps
    "RFPG (relabelled goals)": (RFPG, GOAL_ENV),
    # ... at evaluation only, and without waypoints
    "RFPG (relabelled goals, waypoints at evaluation only)": (AblatedRFPG, {**GOAL_ENV, "waypoints_in_training": False}),
    "RFPG (relabelled goals, no waypoints)": (RFPG, {**GOAL_ENV, "waypoints": False}),
    # FetchReach's config (rfpg.yml's goals variant): a gradient step per env step, the one-step value target, the normalised
    # observation without Fourier features
    "RFPG (relabelled goals, FetchReach's settings)": (
        RFPG,
        {**GOAL_ENV, "train_freq": 1, "horizon": 1, "policy_kwargs": {"features_extractor_kwargs": {"n_frequencies": 0}}},
    ),
    # Novelty exploration: the novelty network and the novelty value U, trained at every gradient step
    "RFPG (novelty_coef=1)": (NoveltyRFPG, {"novelty_coef": 1.0}),
    # ... with an ensemble of five prediction networks as the novelty network
    "RFPG (novelty_coef=1, disagreement)": (NoveltyRFPG, {"novelty_coef": 1.0, "novelty_source": "disagreement"}),
    # Version 0.7's defaults: one gradient step per env step
    "RFPG 0.7 (train_freq=1)": (RFPG, {"train_freq": 1}),
    # The defaults that 0.6 added, each left out: the residual noise, the outcome bound, the Fourier features
    "RFPG (residual_noise=False)": (AblatedRFPG, {"residual_noise": False}),
    "RFPG (outcome_bound=False)": (AblatedRFPG, {"outcome_bound": False}),
    "RFPG (BoxNormalizeExtractor)": (RFPG, {"policy_kwargs": {"features_extractor_class": BoxNormalizeExtractor}}),
    # Versions 0.4 and 0.5 had the same defaults (ablation.py's v0.4 row)
    "RFPG 0.5": (AblatedRFPG, variant_kwargs("v0.4")),
    # RFPG's defaults, one by one: the imagined horizon, the target replay, the actor and the targets updated at every
    # step, and the for-loop Adam
    **{f"RFPG (horizon={horizon})": (RFPG, {"horizon": horizon}) for horizon in (1, 3, 5, 10)},
    "RFPG (target_batch_size=0)": (RFPG, {"target_batch_size": 0}),
    # eq. 4 over imagined rollouts of A: the gradient and the ranking of the sampled actions see 5 steps ahead
    "RFPG (actor_horizon=5)": (RFPG, {"actor_horizon": 5}),
    # The policy-improvement term: off (as in 0.3), and over the whole batch instead of its first 64 states
    "RFPG (n_action_samples=0)": (RFPG, {"n_action_samples": 0}),
    "RFPG (improvement_batch_size=None)": (AblatedRFPG, {"improvement_batch_size": None}),
    "RFPG (policy_delay=1)": (RFPG, {"policy_delay": 1}),
    "RFPG (unfused Adam)": (RFPG, {"policy_kwargs": {"optimizer_kwargs": {}}}),
    # Version 0.2's defaults: one-step targets, no target replay, plain epsilon-greedy, no improvement term
    "RFPG 0.2": (AblatedRFPG, variant_kwargs("v0.2")),
    "DDPG": (DDPG, NOISE),
    # What the fused Adam, RFPG's default, would do for DDPG: not stock, shown for a fair reading of the ratio
    "DDPG (fused Adam)": (DDPG, {**NOISE, "policy_kwargs": {"optimizer_kwargs": {"fused": True}}}),
    "TD3": (TD3, NOISE),
    "SAC": (SAC, {}),
    "TQC": (TQC, {}),
    "CrossQ": (CrossQ, {}),
    "SAC + HER": (SAC, HER),
    "TQC + HER": (TQC, HER),
    "DDPG + HER": (DDPG, {**NOISE, **HER}),
    "TD3 + HER": (TD3, {**NOISE, **HER}),
}
BATCH_SIZE = 256
# Timed deterministic actions per algorithm and round
DECISIONS = 200


def make_env(env_id: str, goal_env: bool, reward_free: bool) -> gym.Env:
    """
    A row's env: on a lake from random starts, its goal-conditioned variant for a row with goals; any other task as it
    is for every row, with w within its own success distance of the goal (``GoalStateQuantityWrapper``) for RFPG on a
    goal task of its own (FetchReach-v4).
    """
    if env_id in GOAL_LAKES:
        return gym.make(GOAL_LAKES[env_id] if goal_env else env_id, start="random")
    env = gym.make(env_id)
    if reward_free and isinstance(env.observation_space, spaces.Dict):
        env = GoalStateQuantityWrapper(env)
    return env


def make_model(name: str, env_id: str, learning_starts: int, seed: int) -> OffPolicyAlgorithm:
    algorithm, kwargs = ALGOS[name]
    kwargs = dict(kwargs)
    policy_kwargs = {"net_arch": [64, 64], **kwargs.pop("policy_kwargs", {})}
    goal_env = kwargs.pop("goal_env", False) or kwargs.get("replay_buffer_class") is HerReplayBuffer
    env = make_env(env_id, goal_env, issubclass(algorithm, RFPG))
    return algorithm(
        "MultiInputPolicy" if isinstance(env.observation_space, spaces.Dict) else "MlpPolicy",
        env,
        learning_starts=learning_starts,
        batch_size=BATCH_SIZE,
        policy_kwargs=policy_kwargs,
        seed=seed,
        device="cpu",
        **kwargs,
    )


def time_env_steps(model: OffPolicyAlgorithm, n_steps: int) -> float:
    """Seconds per env step (with its gradient step) of ``learn()``."""
    start = time.perf_counter()
    model.learn(n_steps, reset_num_timesteps=False)
    return (time.perf_counter() - start) / n_steps


def time_gradient_steps(model: OffPolicyAlgorithm, n_steps: int) -> float:
    """Seconds per gradient step of ``train()`` on the filled replay buffer."""
    start = time.perf_counter()
    model.train(gradient_steps=n_steps, batch_size=BATCH_SIZE)
    return (time.perf_counter() - start) / n_steps


def time_decisions(model: OffPolicyAlgorithm, n_decisions: int) -> float:
    """Seconds per deterministic action for one observation of the env, as an evaluation takes it."""
    observation = model.get_env().reset()
    model.predict(observation, deterministic=True)
    start = time.perf_counter()
    for _ in range(n_decisions):
        model.predict(observation, deterministic=True)
    return (time.perf_counter() - start) / n_decisions


def time_graph_build(model: RFPG) -> float:
    """Seconds to build the waypoint graph again from G, as the first plan after an update of G does."""
    assert model.planner is not None
    observation = model.get_env().reset()
    model.planner.graph = None
    start = time.perf_counter()
    model.predict(observation, deterministic=True)
    return time.perf_counter() - start


def measure(
    env_id: str,
    rounds: int,
    env_steps: int,
    gradient_steps: int,
    warmup: int,
    names: list[str],
    decisions: int = DECISIONS,
    seed: int = 0,
) -> dict[str, dict[str, list[float]]]:
    """
    Per algorithm of ``names``, the seconds per env step, per gradient step and per decision of every round, and per
    build of the waypoint graph where the model plans.
    """
    models = {name: make_model(name, env_id, warmup, seed) for name in names}
    for model in models.values():
        # Random actions, no gradient step: fills the buffer and sets up the logger that train() writes to
        model.learn(warmup)
    timings: dict[str, dict[str, list[float]]] = {name: {"env": [], "gradient": [], "decision": []} for name in names}
    for round_ in range(rounds):
        for name, model in models.items():
            timings[name]["env"].append(time_env_steps(model, env_steps))
            timings[name]["gradient"].append(time_gradient_steps(model, gradient_steps))
            timings[name]["decision"].append(time_decisions(model, decisions))
            if getattr(model, "planner", None) is not None:
                timings[name].setdefault("graph", []).append(time_graph_build(model))  # type: ignore[arg-type]
            print(
                f"round {round_ + 1}/{rounds} {name}: "
                + ", ".join(f"{1000 * values[-1]:.2f} ms per {kind}" for kind, values in timings[name].items()),
                flush=True,
            )
    return timings


def speed_table(timings: dict[str, dict[str, list[float]]], reference: str = "RFPG") -> list[str]:
    reference = reference if reference in timings else next(iter(timings))
    median = {name: {kind: float(np.median(values)) for kind, values in kinds.items()} for name, kinds in timings.items()}
    lines = [
        f"| algo | ms per env step | ms per gradient step | ms per decision | env step {reference} / algo "
        f"| gradient step {reference} / algo |",
        "|---|---|---|---|---|---|",
    ]
    for name, kinds in median.items():
        lines.append(
            f"| {name} | {1000 * kinds['env']:.2f} | {1000 * kinds['gradient']:.2f} | {1000 * kinds['decision']:.2f} | "
            f"{median[reference]['env'] / kinds['env']:.2f} | {median[reference]['gradient'] / kinds['gradient']:.2f} |"
        )
    graphs = {name: kinds["graph"] for name, kinds in median.items() if "graph" in kinds}
    if graphs:
        lines += ["", "| algo | ms per build of the waypoint graph |", "|---|---|"]
        lines += [f"| {name} | {1000 * seconds:.1f} |" for name, seconds in graphs.items()]
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="ContinuousFrozenLake-v0")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--env-steps", type=int, default=1000, help="timed env steps per algorithm and round")
    parser.add_argument("--gradient-steps", type=int, default=1000, help="timed gradient steps per algorithm and round")
    parser.add_argument("--decisions", type=int, default=DECISIONS, help="timed deterministic actions per algorithm and round")
    parser.add_argument("--warmup", type=int, default=1000, help="random steps that fill the buffer (learning_starts)")
    parser.add_argument("--output", type=Path, default=Path(__file__).parent / "results" / "speed.md")
    parser.add_argument("--algos", nargs="+", default=list(ALGOS), choices=list(ALGOS), help="the rows to measure")
    parser.add_argument("--reference", default="RFPG", choices=list(ALGOS), help="the row of the ratios' numerator")
    args = parser.parse_args(argv)

    th.set_num_threads(1)
    load_before = os.getloadavg()[0]
    timings = measure(args.env, args.rounds, args.env_steps, args.gradient_steps, args.warmup, args.algos, args.decisions)
    load_after = os.getloadavg()[0]
    algos = "" if args.env == parser.get_default("env") else f" --env {args.env}"
    if args.algos != list(ALGOS):
        algos += " --algos " + " ".join(f"'{name}'" for name in args.algos)
    if args.reference != parser.get_default("reference"):
        algos += f" --reference '{args.reference}'"
    if args.output != parser.get_default("output"):
        algos += f" --output {args.output}"
    lake = args.env in GOAL_LAKES
    where = f"{args.env} from random starts" if lake else args.env
    goal_rows = "; the rows with HER and with relabelled goals on the goal-conditioned lake" if lake else ""
    lines = [
        "# Speed: RFPG against the baselines",
        "",
        f"Written by `python -m benchmarks.speed --rounds {args.rounds} --env-steps {args.env_steps} "
        f"--gradient-steps {args.gradient_steps} --decisions {args.decisions}{algos}`, all in one process, one torch "
        f"thread, {where}, "
        f"`net_arch=[64, 64]`, batch size {BATCH_SIZE}, `gradient_steps=1` and each algorithm's default `train_freq` "
        f"(1 for the baselines', 2 for RFPG's) unless a row says otherwise, after {args.warmup} random warm-up steps"
        f"{goal_rows}. Median over {args.rounds} interleaved rounds; {os.cpu_count()} CPU cores "
        f"({platform.machine()}), load average {load_before:.1f} before and {load_after:.1f} after; torch {th.__version__}.",
        "",
        "An env step is one step of `learn()`: an action, the env step and its share of the gradient steps (one with "
        "`train_freq=1`, a half with `train_freq=2`). A gradient step is one "
        "step of `train()` alone (TD3 and RFPG update their actor every second one, as their `policy_delay=2` says, "
        "CrossQ every third one). A decision is one deterministic action for one observation, as an evaluation takes "
        "it; with waypoints, on the graph that the first decision after an update of G builds, whose build the last "
        "table times. "
        f"The ratios are {args.reference}'s time over the other algorithm's: 2.0 means it takes twice as long.",
        "",
        *speed_table(timings, args.reference),
    ]
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
