import os

from sb3_rfpg.buffers import StateQuantityReplayBuffer, StateQuantitySamples
from sb3_rfpg.goals import GoalStateQuantityReplayBuffer
from sb3_rfpg.novelty import NoveltyRFPG
from sb3_rfpg.policies import RFPGPolicy
from sb3_rfpg.presets import paper_hyperparams
from sb3_rfpg.rfpg import RFPG
from sb3_rfpg.wrappers import GoalStateQuantityWrapper, StateQuantityWrapper

# Read the version from a single source
version_file = os.path.join(os.path.dirname(__file__), "version.txt")
with open(version_file) as file_handler:
    __version__ = file_handler.read().strip()

__all__ = [
    "RFPG",
    "GoalStateQuantityReplayBuffer",
    "GoalStateQuantityWrapper",
    "NoveltyRFPG",
    "RFPGPolicy",
    "StateQuantityReplayBuffer",
    "StateQuantitySamples",
    "StateQuantityWrapper",
    "paper_hyperparams",
]
