"""What is benchmarked: the env ids and tasks, the algorithms (a zoo algorithm with a config), the suites, their runs."""

import hashlib
import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.zoo import config_entries, config_path

ROOT = Path(__file__).parent.parent.parent
RESULTS = Path(__file__).parent.parent / "results"
# Where a suite trains unless told to write the committed results: a folder of the user's own, which git ignores
LOCAL_RESULTS = RESULTS / "local"
LAKE4, LAKE8 = "ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"
SUCCESS_THRESHOLD = 0.9
# The widest row of learning-curve panels; the value maps show the first MAX_VALUE_MAPS lakes
MAX_PLOT_COLUMNS = 5
MAX_VALUE_MAPS = 4
BOOTSTRAP_REPS = 2000


MOUNTAIN_CAR, LUNAR_LANDER, CARTPOLE = (
    "RewardFreeMountainCarContinuous-v0",
    "RewardFreeLunarLanderContinuous-v3",
    "RewardFreeCartPoleContinuous-v1",
)
FETCH_REACH, FETCH_PUSH = "FetchReach-v4", "FetchPush-v4"
# The same lakes as goal-conditioned tasks (envs/goal_lake.py), for the baselines with HER
GOAL_LAKES = {LAKE4: "ContinuousFrozenLakeGoal-v0", LAKE8: "ContinuousFrozenLakeGoal8x8-v0"}
LAKES = (LAKE4, LAKE8, *GOAL_LAKES.values())
# Envs with failure states and no targets: an episode that lasts until the time limit is a success
SURVIVAL_ENVS = (CARTPOLE,)
# Evaluate the lakes from the fixed start with the sparse reward r = w (the env's defaults), whatever the training env
# The Monitor logs whether each training episode reached a target (the per-seed diagnosis reads it) where the env's own
# info has is_success: the Monitor wraps the env below a config's env_wrapper (PointMaze's success is renamed above it)
SUCCESS_LOGGING_ENVS = (*LAKES, MOUNTAIN_CAR, LUNAR_LANDER, FETCH_REACH, FETCH_PUSH)
SUCCESS_MONITOR_KWARGS = "dict(info_keywords=('is_success',))"


@dataclass(frozen=True)
class Task:
    """
    A task that is not a registered id of its own: a registered env id with env kwargs on top of its config's.

    :param env_id: the registered id, whose config entry (``benchmarks/hyperparams/*.yml``) the task uses
    :param env_kwargs: keyword arguments of ``gym.make``, for training and evaluation alike
    """

    env_id: str
    env_kwargs: dict[str, Any]


def random_lake(size: int, map_seed: int, speed: float) -> Task:
    """A ``generate_random_map`` lake (p = 0.8), in the 8x8 lake's config (200 steps per episode)."""
    return Task(LAKE8, {"map_name": None, "size": size, "map_seed": map_seed, "speed": speed})


# Lakes that are in no config and in no test: unseen maps of two sizes, at two speeds
RANDOM_LAKES = {
    f"RandomLake{size}x{size}-map{map_seed}-speed{speed}": random_lake(size, map_seed, speed)
    for size in (6, 8)
    for speed in (0.3, 0.2)
    for map_seed in range(5)
}
SMOKE_LAKE = "RandomLake4x4-map0-speed0.5"
# Goal-conditioned tasks: the 4x4 goal lake with a new random goal (a frozen cell) in every episode, and
# Gymnasium-Robotics' FetchReach and PointMaze (a new start and goal cell in every episode; the episode ends at the goal)
RANDOM_GOAL_LAKE, RANDOM_GOAL_LAKE8 = "RandomGoalLake4x4", "RandomGoalLake8x8"
# The 8x8 goal lake with random goals on unseen maps: generate_random_map lakes (p = 0.8), in no config and in no test
RANDOM_GOAL_MAPS = {
    f"RandomGoalLake8x8-map{map_seed}": Task(
        GOAL_LAKES[LAKE8], {"goal": "random", "map_name": None, "size": 8, "map_seed": map_seed}
    )
    for map_seed in range(5)
}
POINT_MAZE_UMAZE, POINT_MAZE_MEDIUM = "PointMazeUMaze", "PointMazeMedium"
TASKS: dict[str, Task] = {
    **RANDOM_LAKES,
    SMOKE_LAKE: random_lake(4, 0, 0.5),
    RANDOM_GOAL_LAKE: Task("ContinuousFrozenLakeGoal-v0", {"goal": "random"}),
    RANDOM_GOAL_LAKE8: Task("ContinuousFrozenLakeGoal8x8-v0", {"goal": "random"}),
    **RANDOM_GOAL_MAPS,
    POINT_MAZE_UMAZE: Task("PointMaze_UMaze-v3", {"continuing_task": False}),
    POINT_MAZE_MEDIUM: Task("PointMaze_Medium-v3", {"continuing_task": False}),
}


@dataclass(frozen=True)
class Algorithm:
    """
    An entry of the benchmark: a zoo algorithm with one config.

    :param config: ``<algo>``, the entries of ``benchmarks/hyperparams/<algo>.yml``, or ``<algo>_<variant>``, those of
        its variant (``benchmarks.zoo.config_entries``)
    :param params: ``-params`` overrides of this entry on top of its config (zoo syntax: Python expressions)
    :param goal_env: whether it trains on the goal-conditioned lake (``GOAL_LAKES``) of a suite's lake, for HER; its
        rows keep the lake's name, since the task and the evaluation (from the fixed start to G) are the same
    """

    label: str
    algo: str
    config: str
    params: dict[str, str] = field(default_factory=dict)
    goal_env: bool = False

    def gym_id(self, env_id: str) -> str:
        """The registered id that this entry trains on for a suite's env id or task"""
        registered = TASKS[env_id].env_id if env_id in TASKS else env_id
        return GOAL_LAKES.get(registered, registered) if self.goal_env else registered


ALGORITHMS = {
    "rfpg": Algorithm("RFPG", "rfpg", "rfpg"),
    # eq. 4 over 5 imagined steps of A (docs/algorithm.md, "Looking further ahead on the slow lakes")
    "rfpg_lookahead": Algorithm("RFPG (actor_horizon=5)", "rfpg", "rfpg", {"actor_horizon": "5"}),
    "ddpg": Algorithm("DDPG (r = w)", "ddpg", "ddpg"),
    "ddpg_shaped": Algorithm("DDPG (shaped r, eq. 1)", "ddpg", "ddpg_shaped"),
    # The reward a practitioner writes: r = 10 w - d / n per step
    "ddpg_goal": Algorithm("DDPG (hand-shaped r = 10 w - d/n)", "ddpg", "ddpg_goal"),
    "ddpg_goal_w3": Algorithm("DDPG (hand-shaped r = 3 w - d/n)", "ddpg", "ddpg_goal_w3"),
    # The same reward for SAC, the other baseline a practitioner would start from
    "sac_goal": Algorithm("SAC (hand-shaped r = 10 w - d/n)", "sac", "sac_goal"),
    # Potential-based shaping with the geodesic distance to the goal (Ng et al., 1999): a design that keeps the optimum
    "ddpg_potential": Algorithm("DDPG (potential-based shaping)", "ddpg", "ddpg_potential"),
    "td3": Algorithm("TD3 (r = w)", "td3", "td3"),
    "sac": Algorithm("SAC (r = w)", "sac", "sac"),
    # sb3-contrib's off-policy algorithms on the sparse reward
    "tqc": Algorithm("TQC (r = w)", "tqc", "tqc"),
    "crossq": Algorithm("CrossQ (r = w)", "crossq", "crossq"),
    # The standard tool for sparse goal-reaching: hindsight experience replay on the goal-conditioned lakes
    **{
        f"{key}_her": Algorithm(f"{label} + HER (r = w)", key, f"{key}_her", goal_env=True)
        for key, label in (("sac", "SAC"), ("td3", "TD3"), ("ddpg", "DDPG"), ("tqc", "TQC"))
    },
    # The same with episodes that go on in the goal cell, as Gymnasium-Robotics' goal tasks: the variant in which SB3's
    # relabelled goals are worth what the desired one is (envs/goal_lake.py, terminate_at_goal=False)
    **{
        f"{key}_her_continuing": Algorithm(
            f"{label} + HER (r = w, the goal does not end the episode)", key, f"{key}_her_continuing", goal_env=True
        )
        for key, label in (("sac", "SAC"), ("td3", "TD3"), ("ddpg", "DDPG"), ("tqc", "TQC"))
    },
    # Claim (2) of §3.2: more reward designs for DDPG, eq. 1 with weaker weights and another norm
    "ddpg_shaped_weak": Algorithm("DDPG (shaped r, eq. 1, b = 0.01/n)", "ddpg", "ddpg_shaped_weak"),
    "ddpg_shaped_l1": Algorithm("DDPG (shaped r, eq. 1, b = 0.01/n, L1)", "ddpg", "ddpg_shaped_l1"),
    # Claim (2) for SAC, the other baseline a practitioner starts from: the same reward designs as DDPG's
    "sac_shaped": Algorithm("SAC (shaped r, eq. 1)", "sac", "sac_shaped"),
    "sac_shaped_weak": Algorithm("SAC (shaped r, eq. 1, b = 0.01/n)", "sac", "sac_shaped_weak"),
    "sac_shaped_l1": Algorithm("SAC (shaped r, eq. 1, b = 0.01/n, L1)", "sac", "sac_shaped_l1"),
    "sac_goal_w3": Algorithm("SAC (hand-shaped r = 3 w - d/n)", "sac", "sac_goal_w3"),
    "sac_potential": Algorithm("SAC (potential-based shaping)", "sac", "sac_potential"),
    # Claim (3) of §3.2: small experience pools (the configs' own buffer_size is 1e6, more than any run's steps)
    **{
        f"{key}_buffer_{size}": Algorithm(f"{label}, buffer {size}", key, f"{key}", {"buffer_size": str(size)})
        for key, label in (("rfpg", "RFPG"), ("ddpg", "DDPG (r = w)"))
        for size in (1000, 5000)
    },
    # Gymnasium's own tasks, reward-free (envs/reward_free.py): the baselines train on the env's reward
    "ddpg_env": Algorithm("DDPG (env reward, normal noise 0.1)", "ddpg", "ddpg"),
    "ddpg_ou": Algorithm("DDPG (env reward, OU noise 0.5, the zoo's)", "ddpg", "ddpg_ou"),
    "sac_env": Algorithm("SAC (env reward, the zoo's where it has a config)", "sac", "sac_env"),
    "tqc_env": Algorithm("TQC (env reward, the zoo's)", "tqc", "tqc_env"),
    "rfpg_ou": Algorithm("RFPG (OU noise 0.5, gamma 0.99)", "rfpg", "rfpg_ou"),
    # Goal-conditioned tasks (goal_suite): RFPG with relabelled goals, its two ablations, and SAC and TQC + HER with the
    # zoo's FetchReach settings (and, on PointMaze, which the zoo has no config for, gamma 0.99 and [256, 256])
    "rfpg_goals": Algorithm("RFPG (relabelled goals)", "rfpg", "rfpg_goals"),
    # RFPG(policy, env) with no tuning argument: only what each task fixes (rfpg.yml's `defaults` variant)
    "rfpg_defaults": Algorithm("RFPG (defaults)", "rfpg", "rfpg_defaults"),
    # The defaults with the deterministic action from A-target, the Polyak average of A, always (what the defaults do on
    # a goal task; elsewhere they deploy it until a target is stored)
    "rfpg_defaults_target_deployed": Algorithm(
        "RFPG (defaults, A-target always deployed)", "rfpg", "rfpg_defaults", {"predict_with_target": "True"}
    ),
    # The defaults with P's changes in units of their standard deviations (the lander's tuned config has it, with two
    # more settings)
    "rfpg_defaults_standardized": Algorithm(
        "RFPG (defaults, standardised changes)", "rfpg", "rfpg_defaults", {"policy_kwargs": "dict(standardize_deltas=True)"}
    ),
    # The defaults without waypoints towards far goals (sb3_rfpg.waypoints), with them at evaluation only (training acts
    # as without them), and with gamma from the whole time limit on a goal task, as on the others
    "rfpg_no_waypoints": Algorithm("RFPG (defaults, no waypoints)", "rfpg", "rfpg_defaults", {"waypoints": "False"}),
    "rfpg_waypoints_evaluation": Algorithm(
        "RFPG (defaults, waypoints at evaluation only)", "rfpg_ablation", "rfpg_defaults", {"waypoints_in_training": "False"}
    ),
    "rfpg_episode_discount": Algorithm(
        "RFPG (defaults, gamma from the whole time limit)", "rfpg_ablation", "rfpg_defaults", {"episode_discount": "True"}
    ),
    # The defaults with random actions held for a tenth of the env's time limit on every task, as on goal tasks
    # (benchmarks.readings.AblatedRFPG)
    "rfpg_time_limit_rules": Algorithm(
        "RFPG (defaults, gamma and holds from the time limit)", "rfpg_ablation", "rfpg_defaults", {"time_limit_rules": "True"}
    ),
    # ... and up to 100 steps on every task, gamma from the time limit alone
    "rfpg_gamma_from_time_limit": Algorithm(
        "RFPG (defaults, gamma from the time limit)", "rfpg_ablation", "rfpg_defaults", {"gamma_from_time_limit": "True"}
    ),
    # The same on the lakes, whose entries are the defaults with the suite's protocol
    "rfpg_time_limit_rules_lakes": Algorithm(
        "RFPG (gamma and holds from the time limit)", "rfpg_ablation", "rfpg", {"time_limit_rules": "True"}
    ),
    "rfpg_gamma_from_time_limit_lakes": Algorithm(
        "RFPG (gamma from the time limit)", "rfpg_ablation", "rfpg", {"gamma_from_time_limit": "True"}
    ),
    "rfpg_goals_no_relabelling": Algorithm(
        "RFPG (no relabelling)", "rfpg", "rfpg_goals", {"replay_buffer_kwargs": "dict(n_sampled_goal=0)"}
    ),
    "rfpg_goals_learned_w": Algorithm(
        "RFPG (relabelled goals, imagined ends from Ŵ only)", "rfpg_ablation", "rfpg_goals", {"imagined_goal_w": "False"}
    ),
    "sac_her_goals": Algorithm("SAC + HER", "sac", "sac_her_goals"),
    "tqc_her_goals": Algorithm("TQC + HER", "tqc", "tqc_her_goals"),
}
# The ablations: RFPG on the lakes' config with one reading of the paper or one default switched off
# (benchmarks.readings.AblatedRFPG takes the fixed readings as keyword arguments), each named by what it changes
ABLATIONS = {
    "no_outcome_bound": ("no outcome bound", {"outcome_bound": "False"}),
    "no_residual_noise": ("P's mean next state, no residual noise", {"residual_noise": "False"}),
    "no_explore_until_outcome": ("epsilon-greedy from the first step", {"explore_until_outcome": "False"}),
    "one_step_targets": ("one-step value targets, horizon 1", {"horizon": "1"}),
    "no_target_replay": ("no target replay", {"target_batch_size": "0"}),
    "plain_epsilon_greedy": ("plain epsilon-greedy", {"random_action_repeat": "1"}),
    "no_improvement_term": ("eq. 4 alone, no policy-improvement term", {"n_action_samples": "0"}),
    "no_target_smoothing": ("no target policy smoothing", {"target_policy_noise": "0.0"}),
    "every_step": ("a gradient step per env step", {"train_freq": "1"}),
    "no_fourier": (
        "the normalised observation, no Fourier features",
        {"policy_kwargs": "dict(net_arch=[64, 64], features_extractor_kwargs=dict(n_frequencies=0))"},
    ),
    "one_value_net": ("one value network", {"policy_kwargs": "dict(net_arch=[64, 64], n_values=1)"}),
}
ALGORITHMS.update(
    {
        f"rfpg_{name}": Algorithm(f"RFPG ({label})", "rfpg_ablation", "rfpg", params)
        for name, (label, params) in ABLATIONS.items()
    }
)
# Algorithm 1 as the paper writes it, its readings included (sb3_rfpg.paper_hyperparams)
ALGORITHMS["rfpg_paper"] = Algorithm("RFPG (the paper's Algorithm 1)", "rfpg_ablation", "rfpg_paper")


@dataclass(frozen=True)
class Suite:
    """
    :param algorithms: keys of ``ALGORITHMS``
    :param env_ids: registered env ids, or names of ``TASKS``
    :param seeds: one run per seed
    :param n_timesteps: training steps per env id
    :param n_evaluations: evaluations per run, every ``n_timesteps // n_evaluations`` steps
    :param eval_episodes: episodes per evaluation
    :param hyperparams: ``-params`` overrides on top of the configs (zoo syntax: Python expressions)
    :param reward_designs: the report compares the algorithms other than RFPG as reward designs of one learner
        (claim (2)): the success per design, the best, the worst and the spread, and ``reward_designs.png``
    """

    algorithms: tuple[str, ...]
    env_ids: tuple[str, ...]
    seeds: tuple[int, ...]
    n_timesteps: dict[str, int]
    n_evaluations: int
    eval_episodes: int
    hyperparams: dict[str, str] = field(default_factory=dict)
    reward_designs: bool = False


# Claim (2)'s seven reward designs, as the suffixes of a learner's keys in ALGORITHMS (r = w has none): eq. 1 with
# three weightings, the goal distance with c = 10 and c = 3, and potential-based shaping
REWARD_DESIGNS = ("", "_shaped", "_shaped_weak", "_shaped_l1", "_goal", "_goal_w3", "_potential")


def reward_designs_suite(learner: str) -> Suite:
    """RFPG, with no reward, against ``learner`` under each of ``REWARD_DESIGNS`` on the 4x4 lake (3 seeds)."""
    algorithms = ("rfpg", *(learner + design for design in REWARD_DESIGNS))
    return Suite(algorithms, (LAKE4,), (0, 1, 2), {LAKE4: 20_000}, n_evaluations=10, eval_episodes=50, reward_designs=True)


# The baselines a user would really pick, on the paper's protocol against RFPG, in pieces that each take
# 70-75 minutes on 2 cores from nothing (RFPG's runs, shared by all, included; a TQC env step costs about four RFPG
# steps): a reward that keeps the optimum and the hand-shaped DDPG and SAC (whose runs are the horizon suite's: identical
# settings, shared) and CrossQ on the sparse reward; TQC on the sparse reward; hindsight experience replay on the
# goal-conditioned lakes, with episodes that end at the goal (as the lake's) and that go on there (as
# Gymnasium-Robotics'), TQC + HER apart
BASELINE_PIECES = {
    "baselines_no_her": ("ddpg_goal", "sac_goal", "ddpg_potential", "crossq"),
    "baselines_tqc": ("tqc",),
    "baselines_her": ("sac_her", "ddpg_her", "td3_her"),
    "baselines_tqc_her": ("tqc_her",),
    "baselines_her_continuing": ("sac_her_continuing", "ddpg_her_continuing", "td3_her_continuing"),
    "baselines_tqc_her_continuing": ("tqc_her_continuing",),
}


def both_lakes_suite(algorithms: tuple[str, ...]) -> Suite:
    """RFPG against ``algorithms`` on both lakes, the paper's protocol: 5 seeds, 20k and 40k steps, 20 evaluations."""
    return Suite(
        ("rfpg", *algorithms),
        (LAKE4, LAKE8),
        (0, 1, 2, 3, 4),
        {LAKE4: 20_000, LAKE8: 40_000},
        n_evaluations=20,
        eval_episodes=50,
    )


GOAL_ALGORITHMS = ("rfpg_goals", "rfpg_goals_no_relabelling", "rfpg_goals_learned_w", "sac_her_goals", "tqc_her_goals")


# Steps per goal task: the zoo's 20k on FetchReach; the mazes' goals are tens of steps away; FetchPush, which the zoo
# trains for 1e6 steps, gets what the 2 cores afford
GOAL_TASK_STEPS = {
    FETCH_REACH: 20_000,
    RANDOM_GOAL_LAKE: 20_000,
    # Goals up to about 50 steps (14 cells) from the fixed start: the 8x8 lake's 40k steps and a quarter more for its many
    # goals
    RANDOM_GOAL_LAKE8: 50_000,
    POINT_MAZE_UMAZE: 30_000,
    POINT_MAZE_MEDIUM: 100_000,
    FETCH_PUSH: 50_000,
}


def goal_suite(env_ids: tuple[str, ...]) -> Suite:
    """RFPG with relabelled goals, its ablations and the baselines with HER on goal tasks: 5 seeds."""
    steps = {env_id: GOAL_TASK_STEPS[env_id] for env_id in env_ids}
    return Suite(GOAL_ALGORITHMS, env_ids, (0, 1, 2, 3, 4), steps, n_evaluations=10, eval_episodes=30)


# RFPG's defaults on the goal tasks, one piece per task
GOAL_DEFAULTS_PIECES = {
    "defaults_fetch_reach": FETCH_REACH,
    "defaults_goal_lake": RANDOM_GOAL_LAKE,
    "defaults_point_maze_umaze": POINT_MAZE_UMAZE,
    "defaults_point_maze_medium": POINT_MAZE_MEDIUM,
}


def goal_defaults_suite(env_id: str) -> Suite:
    """
    RFPG's defaults, also without waypoints, with gamma from the whole time limit and with A-target deployed, beside
    the tuned RFPG and SAC and TQC + HER on a goal task, the goals suite's protocol.
    """
    algorithms = (
        "rfpg_defaults",
        "rfpg_no_waypoints",
        "rfpg_episode_discount",
        "rfpg_defaults_target_deployed",
        "rfpg_goals",
        "sac_her_goals",
        "tqc_her_goals",
    )
    return Suite(algorithms, (env_id,), (0, 1, 2, 3, 4), {env_id: GOAL_TASK_STEPS[env_id]}, n_evaluations=10, eval_episodes=30)


SUITES = {
    # A few minutes on 2 cores: RFPG takes about 4 ms per step, DDPG about 3 ms
    "quick": Suite(("rfpg", "ddpg", "ddpg_goal"), (LAKE4,), (0, 1, 2), {LAKE4: 10_000}, n_evaluations=10, eval_episodes=20),
    # Both lakes, paper protocol: RFPG against the baselines to beat, DDPG and SAC with a practitioner's hand-shaped
    # reward
    "horizon": both_lakes_suite(("ddpg_goal", "sac_goal")),
    # Both lakes with eq. 4 over 5 imagined steps of A, against RFPG's defaults (the horizon suite's runs, shared)
    "lookahead": both_lakes_suite(("rfpg_lookahead",)),
    "paper": both_lakes_suite(("ddpg", "ddpg_shaped", "td3", "sac")),
    # Each reading and default of RFPG switched off, and the paper's Algorithm 1, on both lakes
    "defaults_ablation": both_lakes_suite(("rfpg_paper", *(f"rfpg_{name}" for name in ABLATIONS))),
    # Claim (2) of §3.2: RFPG, which has no reward, against DDPG under seven reward designs (the report's "Sensitivity
    # to the reward design" gives each design's success, the best, the worst and the spread)
    "rewards": reward_designs_suite("ddpg"),
    # Claim (2) for SAC: RFPG against SAC under the same seven reward designs, on the same protocol
    "rewards_sac": reward_designs_suite("sac"),
    # Claim (3) of §3.2: experience pools of 1000 and 5000 transitions, and one that keeps every step
    "buffers": Suite(
        ("rfpg_buffer_1000", "rfpg_buffer_5000", "rfpg", "ddpg_buffer_1000", "ddpg_buffer_5000", "ddpg"),
        (LAKE4,),
        (0, 1, 2),
        {LAKE4: 20_000},
        n_evaluations=10,
        eval_episodes=50,
    ),
    # Reward-free on Gymnasium's own tasks: RFPG (its defaults and the suite's protocol) reads only w, the baselines the
    # env's reward; rfpg.yml's `ou` variant, RFPG with the zoo's MountainCar exploration, runs with benchmarks.train
    "gym": Suite(
        ("rfpg", "ddpg_env", "ddpg_ou", "sac_env"),
        (MOUNTAIN_CAR, CARTPOLE),
        (0, 1, 2, 3, 4),
        {MOUNTAIN_CAR: 50_000, CARTPOLE: 20_000},
        n_evaluations=10,
        eval_episodes=10,
    ),
    # Unseen lakes: generate_random_map lakes of two sizes at two speeds, one training seed per map
    "random_lakes": Suite(
        ("rfpg", "rfpg_lookahead", "ddpg_goal"),
        tuple(RANDOM_LAKES),
        (0,),
        {name: 20_000 if task.env_kwargs["size"] == 6 else 30_000 for name, task in RANDOM_LAKES.items()},
        n_evaluations=10,
        eval_episodes=50,
    ),
    # The baselines a user would really pick: the union of BASELINE_PIECES, about 6 hours on 2 cores; its
    # report has every row against RFPG (each piece's runs are shared: run the pieces one by one, then this one's report)
    "baselines": both_lakes_suite(tuple(key for piece in BASELINE_PIECES.values() for key in piece)),
    **{name: both_lakes_suite(algorithms) for name, algorithms in BASELINE_PIECES.items()},
    # MountainCar with RFPG's defaults (no per-env noise or gamma); the gym suite has the baselines
    "mountain_car": Suite(("rfpg",), (MOUNTAIN_CAR,), (0, 1, 2), {MOUNTAIN_CAR: 50_000}, n_evaluations=10, eval_episodes=10),
    # The reward-free lander against DDPG, SAC and TQC on the env's shaped reward (SAC's and TQC's are the zoo's tuned
    # settings), a fifth of the zoo's 5e5 steps
    "lunar": Suite(
        ("rfpg", "ddpg_env", "sac_env", "tqc_env"),
        (LUNAR_LANDER,),
        (0, 1, 2, 3, 4),
        {LUNAR_LANDER: 100_000},
        n_evaluations=10,
        eval_episodes=10,
    ),
    # Goal-conditioned tasks, one piece per task (the union: "goals")
    "goals": goal_suite((FETCH_REACH, RANDOM_GOAL_LAKE, POINT_MAZE_UMAZE, POINT_MAZE_MEDIUM)),
    "goals_fetch_reach": goal_suite((FETCH_REACH,)),
    "goals_lake": goal_suite((RANDOM_GOAL_LAKE,)),
    "goals_point_maze_umaze": goal_suite((POINT_MAZE_UMAZE,)),
    "goals_point_maze_medium": goal_suite((POINT_MAZE_MEDIUM,)),
    # Pushing a block to the goal, far beyond the suite's budget (the zoo trains 1e6 steps): how far each gets in 50k
    # steps, RFPG with relabelled goals against SAC and TQC + HER, one seed (20-30 minutes a run beside another)
    "goals_fetch_push": Suite(
        ("rfpg_goals", "sac_her_goals", "tqc_her_goals"),
        (FETCH_PUSH,),
        (0,),
        {FETCH_PUSH: GOAL_TASK_STEPS[FETCH_PUSH]},
        n_evaluations=10,
        eval_episodes=30,
    ),
    # RFPG's defaults beside the tuned RFPG and the strongest baselines, on each suite's protocol, one piece per task
    # (the tuned and baseline rows are those suites' runs, shared)
    **{name: goal_defaults_suite(env_id) for name, env_id in GOAL_DEFAULTS_PIECES.items()},
    "defaults_cartpole": Suite(
        ("rfpg_defaults", "rfpg_defaults_target_deployed", "rfpg", "ddpg_env", "ddpg_ou", "sac_env"),
        (CARTPOLE,),
        (0, 1, 2, 3, 4),
        {CARTPOLE: 20_000},
        n_evaluations=10,
        eval_episodes=10,
    ),
    "defaults_lunar": Suite(
        ("rfpg_defaults", "rfpg_defaults_standardized", "rfpg", "ddpg_env", "sac_env", "tqc_env"),
        (LUNAR_LANDER,),
        (0, 1, 2, 3, 4),
        {LUNAR_LANDER: 100_000},
        n_evaluations=10,
        eval_episodes=10,
    ),
    # gamma and the holds of random actions from the time limit, on the goal tasks whose tuned configs change both (and
    # UMaze), and on the lakes, which the defaults solve; the committed goal-task rows predate the goal tasks' gamma and
    # waypoints (--rerun measures them with today's defaults)
    "time_limit_rules": Suite(
        ("rfpg_defaults", "rfpg_time_limit_rules", "rfpg_gamma_from_time_limit", "rfpg_goals", "sac_her_goals"),
        (FETCH_REACH, RANDOM_GOAL_LAKE, POINT_MAZE_UMAZE),
        (0, 1, 2, 3, 4),
        {env_id: GOAL_TASK_STEPS[env_id] for env_id in (FETCH_REACH, RANDOM_GOAL_LAKE, POINT_MAZE_UMAZE)},
        n_evaluations=10,
        eval_episodes=30,
    ),
    "time_limit_rules_lakes": both_lakes_suite(("rfpg_time_limit_rules_lakes", "rfpg_gamma_from_time_limit_lakes")),
    # Far goals: RFPG's defaults (waypoints in training and evaluation), without waypoints, with them at evaluation
    # only, with gamma from the whole time limit and with A-target deployed, against SAC and TQC + HER (the goal suites'
    # runs, shared)
    "mazes": Suite(
        (
            "rfpg_defaults",
            "rfpg_no_waypoints",
            "rfpg_waypoints_evaluation",
            "rfpg_episode_discount",
            "rfpg_defaults_target_deployed",
            "sac_her_goals",
            "tqc_her_goals",
        ),
        (POINT_MAZE_MEDIUM, RANDOM_GOAL_LAKE8),
        (0, 1, 2, 3, 4),
        {env_id: GOAL_TASK_STEPS[env_id] for env_id in (POINT_MAZE_MEDIUM, RANDOM_GOAL_LAKE8)},
        n_evaluations=10,
        eval_episodes=30,
    ),
    # The 8x8 goal lake's protocol on unseen maps: RFPG's defaults, 5 seeds per map
    "random_goal_maps": Suite(
        ("rfpg_defaults",),
        tuple(RANDOM_GOAL_MAPS),
        (0, 1, 2, 3, 4),
        {name: GOAL_TASK_STEPS[RANDOM_GOAL_LAKE8] for name in RANDOM_GOAL_MAPS},
        n_evaluations=10,
        eval_episodes=30,
    ),
    # For the tests: every code path in seconds, with learning switched on early
    "smoke": Suite(
        ("rfpg", "ddpg"),
        (LAKE4, SMOKE_LAKE),
        (0,),
        {LAKE4: 400, SMOKE_LAKE: 400},
        n_evaluations=2,
        eval_episodes=2,
        hyperparams={"learning_starts": "100"},
    ),
}


def _zoo_kwargs(kwargs: dict[str, Any]) -> list[str]:
    """Env kwargs in the zoo's command-line syntax, ``key:python-expression``."""
    return [f"{key}:{value!r}" for key, value in kwargs.items()]


@dataclass(frozen=True)
class Run:
    key: str
    env_id: str
    seed: int
    n_timesteps: int
    eval_freq: int
    eval_episodes: int
    hyperparams: dict[str, str]
    config_hash: str

    @property
    def algorithm(self) -> Algorithm:
        return ALGORITHMS[self.key]

    @property
    def name(self) -> str:
        return f"{self.key} {self.env_id} seed {self.seed}"

    @property
    def gym_id(self) -> str:
        """The registered env id: ``env_id`` itself or the id of the task it names (its goal lake for HER entries)"""
        return self.algorithm.gym_id(self.env_id)

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The training env's kwargs: the config's, with the task's on top"""
        entry = config_entries(self.algorithm.config)[self.gym_id]
        return {**entry.get("env_kwargs", {}), **(TASKS[self.env_id].env_kwargs if self.env_id in TASKS else {})}

    @property
    def eval_env_kwargs(self) -> dict[str, Any]:
        """The evaluation env's kwargs on a lake: the task's map, from the fixed start, with the sparse reward r = w"""
        return {**(TASKS[self.env_id].env_kwargs if self.env_id in TASKS else {}), "start": "fixed"}

    def folder(self, output: Path) -> Path:
        return output / "runs" / self.key / self.env_id / f"seed_{self.seed}"

    def command(self, output: Path) -> list[str]:
        command = [
            sys.executable,
            "-m",
            "benchmarks.train",
            "--algo",
            self.algorithm.algo,
            "--env",
            self.gym_id,
            "-conf",
            str(config_path(self.algorithm.config)),
            "--seed",
            str(self.seed),
            "-n",
            str(self.n_timesteps),
            "--eval-freq",
            str(self.eval_freq),
            "--eval-episodes",
            str(self.eval_episodes),
            "--num-threads",
            "1",
            "--device",
            "cpu",
            "-f",
            str(self.folder(output)),
        ]
        variant = self.algorithm.config.partition("_")[2]
        if variant:
            command += ["--variant", variant]
        if self.env_id in TASKS:
            command += ["--env-kwargs", *_zoo_kwargs(self.env_kwargs)]
        if self.gym_id in LAKES:
            command += ["--eval-env-kwargs", *_zoo_kwargs(self.eval_env_kwargs)]
        params = dict(self.hyperparams)
        if self.gym_id in SUCCESS_LOGGING_ENVS:
            params.setdefault("monitor_kwargs", SUCCESS_MONITOR_KWARGS)
        if params:
            command += ["-params", *(f"{key}:{value}" for key, value in params.items())]
        return command


def config_hash(algorithm: Algorithm, env_id: str) -> str:
    """A digest of the config entry (and the task) a run uses, so that editing either makes the run go again."""
    entry = config_entries(algorithm.config)[algorithm.gym_id(env_id)]
    if env_id in TASKS:
        entry = {**entry, "task": asdict(TASKS[env_id])}
    return hashlib.sha256(json.dumps(entry, sort_keys=True).encode()).hexdigest()[:12]


def plan(suite: Suite, n_timesteps: int | None = None, seeds: tuple[int, ...] | None = None) -> list[Run]:
    runs = []
    for key in suite.algorithms:
        for env_id in suite.env_ids:
            steps = n_timesteps or suite.n_timesteps[env_id]
            for seed in seeds or suite.seeds:
                runs.append(
                    Run(
                        key,
                        env_id,
                        seed,
                        steps,
                        max(steps // suite.n_evaluations, 1),
                        suite.eval_episodes,
                        {**suite.hyperparams, **ALGORITHMS[key].params},
                        config_hash(ALGORITHMS[key], env_id),
                    )
                )
    return runs
