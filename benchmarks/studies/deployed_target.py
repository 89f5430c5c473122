"""
How often a trained RFPG model's deterministic policy reaches its target with A and with A-target, the Polyak average
of A, deployed, on the same episodes: the env as the run's evaluations saw it (its config's wrapper and normalisation,
its env kwargs and evaluation env kwargs), env seeds 1,000 on. Success is w = +1 at the end of an episode, as in the
suites' evaluations. Prints one line per policy::

    python -m benchmarks.studies.deployed_target RUN [N_EPISODES]
    python -m benchmarks.studies.deployed_target \\
        benchmarks/results/defaults_point_maze_medium/runs/rfpg_defaults/PointMazeMedium/seed_2/rfpg/PointMaze_Medium-v3_1 60

RUN is the zoo's folder of one run, as a suite writes it (``runs/<algo>/<task>/seed_<n>/rfpg/<env id>_1``): it holds
the final model (``<env id>.zip``) and its settings (``<env id>/config.yml`` and ``<env id>/args.yml``). A model that plans
plans with the waypoint nodes it was saved with.
"""

import sys
from pathlib import Path

import numpy as np
import yaml
from rl_zoo3.utils import create_test_env, get_saved_hyperparams
from stable_baselines3.common.vec_env import VecEnv

import benchmarks.zoo  # noqa: F401  (registers the environments, Gymnasium-Robotics' included)
from sb3_rfpg import RFPG
from sb3_rfpg.buffers import STATE_QUANTITY_KEY

FIRST_SEED = 1_000


def successes(model: RFPG, env: VecEnv, n_episodes: int) -> np.ndarray:
    """Whether each of ``n_episodes`` episodes of the deterministic policy (env seeds ``FIRST_SEED`` on) ends at w = +1."""
    reached = np.zeros(n_episodes, dtype=bool)
    for episode in range(n_episodes):
        env.seed(FIRST_SEED + episode)
        obs = env.reset()
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)  # type: ignore[arg-type]
            obs, _, dones, infos = env.step(action)
            done = bool(dones[0])
        reached[episode] = infos[0][STATE_QUANTITY_KEY] == 1
    return reached


def main(run: Path, n_episodes: int = 60) -> None:
    """
    :param run: the zoo's folder of one run
    :param n_episodes: episodes per policy, the same for both
    """
    settings = next(run.glob("*/args.yml")).parent
    args = yaml.load((settings / "args.yml").read_text(), Loader=yaml.UnsafeLoader)
    env_id = args["env"]
    hyperparams, stats_path = get_saved_hyperparams(str(settings))
    env_kwargs = {**(args.get("env_kwargs") or {}), **(args.get("eval_env_kwargs") or {})}
    env = create_test_env(
        env_id, stats_path=stats_path, seed=FIRST_SEED, should_render=False, hyperparams=hyperparams, env_kwargs=env_kwargs
    )
    model = RFPG.load(run / f"{env_id}.zip", env=env, device="cpu")
    for predict_with_target in (False, True):
        model.policy.predict_with_target = predict_with_target
        share = successes(model, env, n_episodes).mean()
        print(f"{run}, {'A-target' if predict_with_target else 'A'}: {share:.1%} of {n_episodes} episodes at their target")
    env.close()


if __name__ == "__main__":
    main(Path(sys.argv[1]), *(int(value) for value in sys.argv[2:3]))
