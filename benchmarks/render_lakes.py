"""Draw both registered lakes with ``render_mode="rgb_array"`` into ``docs/images/``::

python -m benchmarks.render_lakes
"""

from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt

import sb3_rfpg_envs  # noqa: F401

OUTPUT = Path(__file__).parent.parent / "docs" / "images"


def main() -> None:
    OUTPUT.mkdir(parents=True, exist_ok=True)
    for env_id in ("ContinuousFrozenLake-v0", "ContinuousFrozenLake8x8-v0"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        plt.imsave(OUTPUT / f"{env_id}.png", env.render())


if __name__ == "__main__":
    main()
