"""The checks of a saved model's file that ``RFPG.load`` makes before and while SB3 reads it."""

import contextlib
import io
import json
import pathlib
import zipfile
from collections.abc import Iterator
from typing import Any

# The algorithm of this package that saves the policies of each of its modules
ALGORITHMS = {"sb3_rfpg.policies": "RFPG", "sb3_rfpg.novelty": "NoveltyRFPG"}


def check_model_file(
    path: str | pathlib.Path | io.BufferedIOBase, policy_module: str = "sb3_rfpg.policies"
) -> dict[str, Any] | None:
    """
    Read the ``data`` member of a saved model and raise a ``ValueError`` that says what to do when it cannot be
    a model of the loading algorithm: a damaged file, or a model of another algorithm. Reads the file only.

    :param path: what ``RFPG.load`` was given
    :param policy_module: the module of the loading algorithm's policies (``NoveltyRFPG``'s are in ``sb3_rfpg.novelty``)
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
    if module in ALGORITHMS and module != policy_module:
        algorithm = ALGORITHMS[module]
        raise ValueError(
            f"{name} holds a model of {algorithm}, not of {ALGORITHMS.get(policy_module, 'RFPG')}: "
            f"sb3_rfpg.{algorithm}.load reads it."
        )
    return data


@contextlib.contextmanager
def network_shapes_checked(path: str | pathlib.Path | io.BufferedIOBase) -> Iterator[None]:
    """
    Turn torch's size mismatch, where the networks saved in ``path`` have other shapes than those built from the
    model's settings, into a ``ValueError`` that says what to do.
    """
    try:
        yield
    except RuntimeError as error:
        if "size mismatch" not in str(error):
            raise
        raise ValueError(
            f"The networks saved in {path} have other shapes than those RFPG builds from the model's settings: it was "
            "saved by a version of sb3-rfpg whose networks see other features of the observation (before 1.1, unbounded "
            "coordinates had constant sines and cosines), or custom_objects changed its policy_kwargs. Load it with the "
            "version that saved it, or train it again."
        ) from error
