"""How well P learns a task's one-step dynamics, with and without standardised changes (``standardize_deltas``).

P regresses the change of the observation (eq. 7). In the observation space's half-widths the coordinates of a task
can change on scales that differ by orders of magnitude: on the lander a leg's contact flag (bounds [0, 1]) changes
by 2 when the leg touches the ground, a frame's velocity (bounds [-10, 10]) by about 0.002. The squared error is then
the contacts' and the crashes', and P can leave the flight itself unlearned. This trains P alone, offline and from the
same transitions, in both units, and measures on held-out transitions:

- **error**: the mean |P(s, a) - s'| of each coordinate in flight (no leg on the ground, above 0.25), beside the
  error of predicting no change at all;
- **main / side**: P's change of the vertical velocity between the main engine at full and off, and of the angular
  velocity between the side engines at full right and full left, averaged over the flight states, beside the env's own
  (from states reached by replaying the same actions).

The transitions come from the env's own heuristic controller (``gymnasium.envs.box2d.lunar_lander.heuristic``) with
30 % of its actions replaced by uniformly random ones, and from uniformly random actions. Writes
``benchmarks/results/model_error.md``::

    python -m benchmarks.studies.model_error
"""

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.envs.box2d.lunar_lander import heuristic

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg import RFPG

RESULTS = Path(__file__).parents[1] / "results"
ENV_ID = "RewardFreeLunarLanderContinuous-v3"
COORDINATES = ("x", "y", "vx", "vy", "angle", "angular v", "leg 1", "leg 2")
# The actions whose effect is compared: (coordinate, action A, action B)
EFFECTS = {"main": (3, (1.0, 0.0), (-1.0, 0.0)), "side": (5, (0.0, 1.0), (0.0, -1.0))}


def collect(n_transitions: int, random_share: float, first_seed: int, rng: np.random.Generator) -> tuple[th.Tensor, ...]:
    """(s, a, s') of whole episodes until ``n_transitions``: the heuristic's actions, each random with ``random_share``."""
    env = gym.make(ENV_ID)
    observations, actions, next_observations = [], [], []
    episode = 0
    while len(observations) < n_transitions:
        obs, _ = env.reset(seed=first_seed + episode)
        episode += 1
        terminated = truncated = False
        while not (terminated or truncated):
            if rng.random() < random_share:
                action = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
            else:
                action = np.asarray(heuristic(env.unwrapped, obs), dtype=np.float32)
            next_obs, _, terminated, truncated, _ = env.step(action)
            observations.append(obs)
            actions.append(action)
            next_observations.append(next_obs)
            obs = next_obs
    return tuple(th.as_tensor(np.array(part)) for part in (observations, actions, next_observations))


def in_flight(observations: th.Tensor, next_observations: th.Tensor) -> th.Tensor:
    legs = observations[:, 6:].sum(dim=1) + next_observations[:, 6:].sum(dim=1)
    return (legs == 0) & (observations[:, 1] > 0.25)


def env_effects(n_states: int = 15, seed: int = 0) -> dict[str, float]:
    """The env's own change of each compared coordinate between its two actions, in flight states of the heuristic."""
    effects: dict[str, list[float]] = {name: [] for name in EFFECTS}
    for state in range(n_states):
        episode, n_steps = seed + state // 3, 20 * (1 + state % 3)
        for name, (coordinate, first, second) in EFFECTS.items():
            ends = []
            for action in (first, second):
                env = gym.make(ENV_ID)
                obs, _ = env.reset(seed=episode)
                for _ in range(n_steps):
                    obs, *_ = env.step(np.asarray(heuristic(env.unwrapped, obs), dtype=np.float32))
                ends.append(env.step(np.asarray(action, dtype=np.float32))[0])
            effects[name].append(float(ends[0][coordinate] - ends[1][coordinate]))
    return {name: float(np.mean(values)) for name, values in effects.items()}


def train_predictor(standardize: bool, train: tuple[th.Tensor, ...], n_steps: int, batch_size: int = 256):
    """A fresh P of RFPG's lander networks, trained by eq. 7 alone on ``train``, as RFPG trains it."""
    model = RFPG("MlpPolicy", ENV_ID, seed=0, policy_kwargs=dict(net_arch=[64, 64], standardize_deltas=standardize))
    predictor = model.predictor
    observations, actions, next_observations = train
    if standardize:
        predictor.fit_delta_scale(observations[:10_000], next_observations[:10_000])
    for _ in range(n_steps):
        batch = th.randint(len(observations), (batch_size,))
        loss, _, _ = predictor.loss(observations[batch], actions[batch], next_observations[batch])
        predictor.optimizer.zero_grad()
        loss.backward()
        predictor.optimizer.step()
    return predictor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--transitions", type=int, default=20_000, help="training transitions of each source")
    parser.add_argument("--steps", type=int, default=6_000, help="gradient steps of eq. 7")
    parser.add_argument("--output", type=Path, default=RESULTS / "model_error.md")
    args = parser.parse_args()
    th.manual_seed(0)
    th.set_num_threads(1)
    rng = np.random.default_rng(0)
    heuristic_part, random_part = collect(args.transitions, 0.3, 0, rng), collect(args.transitions, 1.0, 10_000, rng)
    train = tuple(th.cat(pair) for pair in zip(heuristic_part, random_part, strict=True))
    observations, actions, next_observations = collect(5_000, 0.3, 50_000, rng)
    flight = in_flight(observations, next_observations)
    flight_states = observations[flight]
    rows = [
        "| no change | "
        + " | ".join(f"{e:.4f}" for e in (next_observations - observations).abs()[flight].mean(dim=0).tolist())
        + " | | |",
    ]
    truth = env_effects()
    rows.append("| the env | " + " | ".join("" for _ in COORDINATES) + f" | {truth['main']:.4f} | {truth['side']:.4f} |")
    for standardize in (False, True):
        predictor = train_predictor(standardize, train, args.steps)
        with th.no_grad():
            errors = (predictor(observations, actions) - next_observations).abs()[flight].mean(dim=0).tolist()
            effects = []
            for coordinate, first, second in EFFECTS.values():
                changes = [predictor(flight_states, th.tensor(a).expand(len(flight_states), 2)) for a in (first, second)]
                effects.append((changes[0] - changes[1])[:, coordinate].mean().item())
        label = "standardised (`standardize_deltas=True`)" if standardize else "half-widths (the default)"
        rows.append(f"| P, {label} | " + " | ".join(f"{e:.4f}" for e in errors) + f" | {effects[0]:.4f} | {effects[1]:.4f} |")
    lines = [
        "# How well P learns the lander's flight",
        "",
        f"Written by `python -m benchmarks.studies.model_error`: P of `[64, 64]` trained alone by eq. 7 for {args.steps} "
        f"steps of 256 on {2 * args.transitions} transitions (the heuristic controller with 30 % random actions, and "
        f"uniformly random actions), measured on {int(flight.sum())} held-out flight transitions. **Error**: mean "
        "|P(s, a) - s'| per coordinate; **main**: the change of the vertical velocity between the main engine at full and "
        "off; **side**: that of the angular velocity between the side engines at full right and full left.",
        "",
        "| model | " + " | ".join(f"error {name}" for name in COORDINATES) + " | main | side |",
        "|---|" + "---|" * (len(COORDINATES) + 2),
        *rows,
    ]
    args.output.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
