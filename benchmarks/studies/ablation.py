"""Measure RFPG's readings of the paper and its defaults on the lake, over several seeds, as each release had them.

The variants pin the defaults of the release that they were measured with (``V02`` ... ``V07``), so that the records in
``benchmarks/results/ablation*/`` can be read and extended. Today's readings and defaults, each switched off, are the
arms of the suite runner's ``defaults_ablation`` suite (``python -m benchmarks.suite --suite defaults_ablation``).
Each variant changes some of RFPG's keyword arguments. Every run trains on random starts and is evaluated from the
fixed start (with the 10 % slip) every ``--eval-freq`` steps. Results go to
``benchmarks/results/ablation/<variant>.json`` and the table ``benchmarks/results/ablation/summary.md``::

    python -m benchmarks.studies.ablation --variants default sampled --seeds 0 1 2 3 4 --steps 20000 --jobs 2
"""

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

RESULTS = Path(__file__).parents[1] / "results" / "ablation"


def pinned(base: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """``base`` with ``changes`` on top; their ``policy_kwargs`` are merged, not replaced."""
    policy_kwargs = {**base.get("policy_kwargs", {}), **changes.pop("policy_kwargs", {})}
    return {**base, **changes, **({"policy_kwargs": policy_kwargs} if policy_kwargs else {})}


# The defaults of version 0.7: a gradient step per env step, not one per two
V07 = {"train_freq": 1}
# The defaults of version 0.6: also epsilon-greedy from the first step, not all random until the first w != 0
V06 = {**V07, "explore_until_outcome": False}
# The defaults of versions 0.4 and 0.5 (gamma 0.95; the networks see the normalised observation, no Fourier features;
# no outcome bound; P's mean next state, no residual noise): every row measured before 0.6 pins them. A features extractor is
# named by its class in sb3_rfpg.features
V04 = {
    **V06,
    "gamma": 0.95,
    "outcome_bound": False,
    "residual_noise": False,
    "policy_kwargs": {"features_extractor_class": "BoxNormalizeExtractor"},
}
# The defaults of version 0.3 (and no policy-improvement term): the rows of results/ablation_long_horizon/ that predate
# 0.4
V03 = pinned(V04, n_action_samples=0)
# The defaults of version 0.2 (and one-step value targets, no target replay, plain epsilon-greedy): the rows of
# results/ablation/ and results/ablation_8x8/ that predate 0.3 were measured with them, and pin them
V02 = pinned(V03, horizon=1, target_batch_size=0, random_action_repeat=1)
# The defaults before version 0.2 (policy_delay=1, for-loop Adam), with which the rows that pin them were measured
ALGORITHM_1 = pinned(V02, policy_delay=1, policy_kwargs={"optimizer_kwargs": {}})
# Each variant: RFPG keyword arguments on top of the defaults
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "v0.2": V02,
    "v0.3": V03,
    "v0.4": V04,
    # Every network updated at every gradient step, as Algorithm 1 does
    "algorithm_1": ALGORITHM_1,
    "separate_special_loss": ALGORITHM_1,
    # Value targets of other readings of eq. 5 (subclasses below): TD(0) on the sampled s', and the larger of the
    # imagined target and the best of n_action_samples random actions
    "sampled": ALGORITHM_1,
    "best": pinned(V02, n_action_samples=16),
    "improvement": pinned(ALGORITHM_1, n_action_samples=16),
    "policy_delay_2": pinned(V02, policy_delay=2, policy_kwargs={"optimizer_kwargs": {}}),
    "lr_3e-4": pinned(V02, learning_rate=3e-4),
    "big_value": pinned(V02, policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [256, 256], "pn": [64, 64]}}),
    "paper": pinned(
        V02, gamma=0.9, target_policy_noise=0.0, policy_delay=1, policy_kwargs={"n_values": 1, "optimizer_kwargs": {}}
    ),
    "one_value_head": pinned(V02, policy_kwargs={"n_values": 1}),
    "no_smoothing": pinned(V02, target_policy_noise=0.0),
    **{f"gamma_{gamma}": pinned(V02, gamma=gamma) for gamma in (0.9, 0.97, 0.98, 0.99)},
    "eps_0.3": pinned(V02, exploration_rate=0.3),
    "eps_0.0": pinned(V02, exploration_rate=0.0),
    # Version 0.3's long-horizon defaults, one at a time: the imagined horizon H, the learned end of episode
    # against the env's own W(s), the target replay and the temporally-extended exploration
    **{f"horizon_{h}": pinned(V03, horizon=h) for h in (1, 3, 10)},
    "oracle_w": V03,
    "no_target_replay": pinned(V03, target_batch_size=0),
    "no_repeat": pinned(V03, random_action_repeat=1),
    "no_repeat_eps_0.3": pinned(V03, random_action_repeat=1, exploration_rate=0.3),
    "v0.2_repeat": pinned(V02, random_action_repeat=100),
    # Version 0.4's plateau remedy, the policy-improvement term: over the whole batch instead of 64 states
    "improvement_whole_batch": pinned(V04, improvement_batch_size=None),
    # Version 0.5's changes: half the gradient steps (one every second env step, not kept), and value targets raised
    # to what the stored segment got from the state, measured before the Fourier features
    "train_freq_2": pinned(V04, train_freq=2),
    "outcome_bound": pinned(V04, outcome_bound=True),
    "outcome_bound_train_freq_2": pinned(V04, outcome_bound=True, train_freq=2),
    # Version 0.6's defaults (gamma 0.99, Fourier features, the outcome bound, residual noise), and each of them left out
    "v0.6": V06,
    "gamma_0.95": pinned(V06, gamma=0.95),
    "no_residual_noise": pinned(V06, residual_noise=False),
    "no_outcome_bound": pinned(V06, outcome_bound=False),
    "no_fourier": pinned(V06, policy_kwargs={"features_extractor_class": "BoxNormalizeExtractor"}),
    # Version 0.7's defaults (v0.6 is them with all random until the first w != 0 left out)
    "v0.7": V07,
    # Version 0.8's defaults (v0.7 is them with a gradient step per env step)
    "v0.8": {},
}


def variant_kwargs(variant: str) -> dict[str, Any]:
    """RFPG's keyword arguments for ``variant`` (a new dict), with a features extractor named by its class resolved."""
    from sb3_rfpg import features

    kwargs = pinned(VARIANTS[variant])
    extractor = kwargs.get("policy_kwargs", {}).get("features_extractor_class")
    if isinstance(extractor, str):
        kwargs["policy_kwargs"]["features_extractor_class"] = getattr(features, extractor)
    return kwargs


def separate_special_loss_rfpg():
    """RFPG whose value loss averages the special states apart from the general states and adds both means."""
    from torch.nn import functional as F

    from benchmarks.readings import AblatedRFPG

    class SeparateSpecialLossRFPG(AblatedRFPG):
        def _sample_batch(self, batch_size):
            self._n_general = batch_size
            return super()._sample_batch(batch_size)

        def _value_loss(self, values, targets):
            n_general = self._n_general
            loss = F.mse_loss(values[:n_general], targets[:n_general].expand_as(values[:n_general]))
            if len(values) > n_general:
                loss = loss + F.mse_loss(values[n_general:], targets[n_general:].expand_as(values[n_general:]))
            return loss

    return SeparateSpecialLossRFPG


def sampled_target_rfpg():
    """RFPG whose value target is TD(0) on the sampled s', gamma * G-target(s'), a special s' its own w (horizon=1)."""
    import torch as th

    from benchmarks.readings import AblatedRFPG
    from sb3_rfpg.targets import outcome_bounded, special_states

    class SampledTargetRFPG(AblatedRFPG):
        def _value_targets(self, batch, residuals=None):
            sampled = batch.sampled
            next_values = self.value_net_target(sampled.next_observations).min(dim=1, keepdim=True).values
            targets = th.where(special_states(sampled), sampled.state_quantities, self.gamma * next_values)
            if self.outcome_bound:
                targets = outcome_bounded(targets, sampled.steps_to_outcome, sampled.outcomes, self.gamma)
            return targets.clamp(-1.0, 1.0)

    return SampledTargetRFPG


def best_target_rfpg():
    """RFPG whose value target is the larger of the imagined one and gamma * G-target(P(s, a)) at the best sampled a."""
    import torch as th

    from benchmarks.readings import AblatedRFPG
    from sb3_rfpg.targets import outcome_bounded

    class BestTargetRFPG(AblatedRFPG):
        def _value_targets(self, batch, residuals=None):
            sampled = batch.sampled
            targets = self.imagination.value_targets(sampled.observations, residuals)
            _, sampled_values = self.imagination.best_sampled_actions(sampled.observations, self.value_net_target)
            targets = th.maximum(targets, self.gamma * sampled_values)
            if self.outcome_bound:
                targets = outcome_bounded(targets, sampled.steps_to_outcome, sampled.outcomes, self.gamma)
            return targets.clamp(-1.0, 1.0)

    return BestTargetRFPG


def oracle_w_rfpg(env_id: str):
    """RFPG whose imagined rollouts end where the lake's own W(s) says, instead of at P's learned Ŵ."""
    import gymnasium as gym
    import torch as th

    from benchmarks.readings import AblatedRFPG

    lake = gym.make(env_id).unwrapped

    class OracleWRFPG(AblatedRFPG):
        def _setup_model(self) -> None:
            super()._setup_model()
            predictor = self.predictor

            def imagine(obs, actions, noise=None, features=None):
                next_obs = predictor(obs, actions, noise, features)
                special = lake.state_quantity(next_obs.cpu().numpy()) != 0
                return next_obs, th.as_tensor(special, dtype=th.float32, device=next_obs.device).reshape(-1, 1)

            predictor.imagine = imagine

    return OracleWRFPG


def evaluate_success(model, env_id: str, n_episodes: int, seed: int) -> float:
    """Success rate of the deterministic policy from the fixed start."""
    import gymnasium as gym

    env = gym.make(env_id)
    successes = 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
    return successes / n_episodes


def run(variant: str, seed: int, env_id: str, steps: int, eval_freq: int, eval_episodes: int) -> dict[str, Any]:
    import gymnasium as gym
    import torch as th
    from stable_baselines3.common.callbacks import BaseCallback

    import sb3_rfpg_envs  # noqa: F401
    from benchmarks.readings import AblatedRFPG

    th.set_num_threads(1)
    curve: list[tuple[int, float]] = []

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % eval_freq == 0:
                curve.append((self.num_timesteps, evaluate_success(self.model, env_id, eval_episodes, 10_000)))
            return True

    if variant == "separate_special_loss":
        algorithm = separate_special_loss_rfpg()
    elif variant == "sampled":
        algorithm = sampled_target_rfpg()
    elif variant == "best":
        algorithm = best_target_rfpg()
    elif variant == "oracle_w":
        algorithm = oracle_w_rfpg(env_id)
    else:
        algorithm = AblatedRFPG
    model = algorithm("MlpPolicy", gym.make(env_id, start="random"), seed=seed, **variant_kwargs(variant))
    start = time.perf_counter()
    model.learn(steps, callback=Evaluate())
    return {"variant": variant, "env_id": env_id, "seed": seed, "curve": curve, "seconds": time.perf_counter() - start}


def summarise(results_dir: Path) -> str:
    paths = sorted(results_dir.glob("*.json"))
    env_ids = sorted({run.get("env_id", "ContinuousFrozenLake-v0") for path in paths for run in json.loads(path.read_text())})
    lines = [
        f"# RFPG variants on {', '.join(env_ids)}",
        "",
        "Written by `python -m benchmarks.studies.ablation`. Success from the fixed start, deterministic policy, 10 % slip.",
        "",
        "| variant | kwargs | steps | final success per seed (%) | seeds >= 90 % | mean (%) | s per run |",
        "|---|---|---|---|---|---|---|",
    ]
    for path in paths:
        runs = json.loads(path.read_text())
        finals = [run["curve"][-1][1] * 100 for run in runs]
        steps = runs[0]["curve"][-1][0]
        kwargs = json.dumps(VARIANTS.get(path.stem, {}))
        seconds = np.mean([run["seconds"] for run in runs])
        lines.append(
            f"| {path.stem} | `{kwargs}` | {steps} | {', '.join(f'{s:.0f}' for s in finals)} | "
            f"{sum(s >= 90 for s in finals)}/{len(finals)} | {np.mean(finals):.0f} | {seconds:.0f} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variants", nargs="+", default=["default"], choices=sorted(VARIANTS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--env", default="ContinuousFrozenLake-v0")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--eval-freq", type=int, default=2_500)
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--output", type=Path, default=RESULTS)
    parser.add_argument("--summary-only", action="store_true", help="only rewrite summary.md from the results there")
    args = parser.parse_args()

    args.output.mkdir(parents=True, exist_ok=True)
    if args.summary_only:
        (args.output / "summary.md").write_text(summarise(args.output))
        return
    with ProcessPoolExecutor(args.jobs) as pool:
        futures = {
            (variant, seed): pool.submit(run, variant, seed, args.env, args.steps, args.eval_freq, args.eval_episodes)
            for variant in args.variants
            for seed in args.seeds
        }
        for variant in args.variants:
            runs = [futures[(variant, seed)].result() for seed in args.seeds]
            (args.output / f"{variant}.json").write_text(json.dumps(runs))
            finals = [run["curve"][-1][1] for run in runs]
            print(variant, [f"{100 * s:.0f}" for s in finals], flush=True)
    (args.output / "summary.md").write_text(summarise(args.output))


if __name__ == "__main__":
    main()
