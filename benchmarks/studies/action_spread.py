"""How much the choice of one action moves G(P(s, a)), beside G's own error, for the trained RFPG models of a suite.

Eq. 4's gradient and the policy-improvement term both rank actions by the value of one imagined step. Where one step
changes the state little, the values of the best and the worst action differ by less than G is wrong by, and the
ranking sees mostly G's noise. Along episodes of a final model's deterministic policy this measures, at each state s_t:

- **spread**: max - min of G(P(s_t, a)) over uniformly random actions a (G: the minimum over its ensemble, as A
  climbs it);
- **error**: |G(s_t) - gamma^(T-t)·w_T|, where T is the step at which the episode ended in a target or a failure of
  state quantity w_T (episodes cut by the time limit have no known outcome and are left out).

Reads the final models that ``benchmarks.suite`` left in ``benchmarks/results/<suite>/runs/rfpg/`` and writes
``benchmarks/results/action_spread.md``::

    python -m benchmarks.studies.action_spread
"""

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

import sb3_rfpg_envs  # noqa: F401  (registers the environments)
from sb3_rfpg import RFPG
from sb3_rfpg.buffers import STATE_QUANTITY_KEY

RESULTS = Path(__file__).parents[1] / "results"
# (suite, env id): the reward-free tasks with a terminal outcome, one that RFPG solves and one that it does not
TASKS = (("gym", "RewardFreeMountainCarContinuous-v0"), ("lunar", "RewardFreeLunarLanderContinuous-v3"))


def action_spread(model: RFPG, env: gym.Env, episodes: int = 4, n_actions: int = 64, seed: int = 1000) -> dict[str, float]:
    """
    The medians over the states of the episodes that ended in an outcome of the spread of G(P(s, a)) over
    ``n_actions`` random actions and of G's error, and the share of those states whose spread is below the error.

    :param env: reset with ``seed + episode`` before each episode
    """
    policy = model.policy
    spreads, errors = [], []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        states = []
        terminated = truncated = False
        while not (terminated or truncated):
            states.append(obs)
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
        if not terminated:
            continue
        observations = th.as_tensor(np.array(states), dtype=th.float32, device=model.device)
        n_states = len(states)
        candidates = th.rand((n_states, n_actions, env.action_space.shape[0]), device=model.device) * 2 - 1
        with th.no_grad():
            values = policy.value_net(observations).min(dim=1).values.cpu().numpy()
            next_values = policy.value_net(policy.predictor.predict_candidates(observations, candidates))
            next_values = next_values.min(dim=1).values.reshape(n_states, n_actions).cpu().numpy()
        outcome = info[STATE_QUANTITY_KEY] * model.gamma ** (n_states - np.arange(n_states))
        spreads.append(next_values.max(axis=1) - next_values.min(axis=1))
        errors.append(np.abs(values - outcome))
    if not spreads:
        raise ValueError("no episode ended in a target or a failure: the error of G is not known")
    spread, error = np.concatenate(spreads), np.concatenate(errors)
    return {
        "episodes": len(spreads),
        "states": len(spread),
        "spread": float(np.median(spread)),
        "error": float(np.median(error)),
        "below": float(np.mean(spread < error)),
    }


def final_models(suite: str, env_id: str) -> list[tuple[int, Path]]:
    """(seed, path) of each final RFPG model of ``suite`` on ``env_id``, by seed."""
    folder = RESULTS / suite / "runs" / "rfpg" / env_id
    return sorted((int(path.parts[-4].removeprefix("seed_")), path) for path in folder.glob(f"seed_*/rfpg/*/{env_id}.zip"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=4, help="evaluation episodes per model")
    parser.add_argument("--output", type=Path, default=RESULTS / "action_spread.md")
    args = parser.parse_args()
    th.manual_seed(0)
    th.set_num_threads(1)
    rows = []
    for suite, env_id in TASKS:
        for seed, path in final_models(suite, env_id):
            measured = action_spread(RFPG.load(path, device="cpu"), gym.make(env_id), episodes=args.episodes)
            rows.append(
                f"| {env_id} | {suite} | {seed} | {measured['episodes']} | {measured['states']} | {measured['spread']:.4f} "
                f"| {measured['error']:.4f} | {100 * measured['below']:.0f} |"
            )
    lines = [
        "# How much one action moves G",
        "",
        "Written by `python -m benchmarks.studies.action_spread` from the final RFPG models of each suite's runs. Along "
        f"{args.episodes} episodes of each model's deterministic policy (env seeds 1000 on), for the episodes that "
        "ended in a target or a failure: **spread**, the median over the states of max - min of G(P(s, a)) over 64 "
        "uniformly random actions; **error**, the median of |G(s_t) - gamma^(T-t)·w_T|; **below**, the share of the "
        "states where the spread is smaller than the error.",
        "",
        "| env_id | suite | seed | episodes | states | spread | error | below (%) |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ]
    args.output.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
