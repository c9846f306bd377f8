"""Slim (policy-only) model files: writing them, and converting full ones only once verified.

A slim zip keeps of SB3's zip what acting needs:

``data``
    the full file's JSON data unchanged (spaces, policy class and arguments, task record, counters), with
    :data:`~sb3_dair.tools.model_zip.SLIM_KEY` added: the mark that tells the kinds apart
``policy.pth``
    the policy weights that ``predict`` and ``get_attention`` use (:func:`~sb3_dair.tools.model_zip.inference_keys`:
    the actors of SAC, TD3, TQC, DAIR and MADDPG; the whole policy of PPO / A2C), byte for byte the full file's
``_stable_baselines3_version``, ``system_info.txt``
    as in the full file

and leaves out the optimiser states (``*optimizer.pth``), the critics and target networks, and the learned
temperatures (``pytorch_variables.pth``), which only training reads: a DAIR model's 2.77 MB become 0.24 MB. The
replay buffer is never in a model zip. :func:`slim_content` makes one from a full file (``save_model(..., slim=True)``
from a model); :func:`convert_file` (``python -m sb3_dair slim PATH...``) replaces a full file by its slim copy only
after :func:`verify_slim` found the kept tensors byte-equal, the data equal, and the two models' actions equal.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_dair.tools.algorithms import algorithm_class
from sb3_dair.tools.files import atomic_write
from sb3_dair.tools.model_zip import POLICY_MEMBER, SLIM_KEY, ModelFile, inference_keys

SLIM_FORMAT, SLIM_VERSION = "sb3_dair slim model", 1
#: the members copied from the full file as they are
COPIED_MEMBERS = ("_stable_baselines3_version", "system_info.txt")
#: a fixed time stamp for the members, so that a file converted twice is the same file
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: observations on which a conversion compares the two files' actions
CHECKED_OBSERVATIONS = 16


class SlimConversionError(ValueError):
    """A slim copy that does not act like its full file (the full file is left as it is)."""


def save_model(model: BaseAlgorithm, path: str | os.PathLike, slim: bool = False) -> Path:
    """``model.save`` to ``path`` (``.zip`` added when missing), atomically.

    :param slim: write the slim (policy-only) zip instead (the acting weights and
        the data, no optimiser states; a DAIR model's 0.24 MB instead of 2.77 MB): enough to evaluate, draw and
        transfer the model, not to train it further
    """
    path = Path(path)
    path = path if path.suffix == ".zip" else path.with_name(path.name + ".zip")
    if not slim:
        return atomic_write(path, model.save)
    content = slim_content(ModelFile.of_model(model, path))
    return atomic_write(path, lambda temporary: temporary.write_bytes(content))


def _member(archive: zipfile.ZipFile, name: str, content: bytes) -> None:
    archive.writestr(zipfile.ZipInfo(name, date_time=_ZIP_TIME), content, compress_type=zipfile.ZIP_DEFLATED)


def slim_content(full: ModelFile) -> bytes:
    """The bytes of the slim zip of ``full`` (see the module docstring); a slim file's own bytes."""
    if full.slim:
        return full.content
    weights = full.policy_weights()
    kept = {key: weights[key].clone() for key in inference_keys(weights)}  # clone: no view keeps a larger storage
    tensors = io.BytesIO()
    th.save(kept, tensors)
    prefix = "actor." if all(key.startswith("actor.") for key in kept) else ""
    data = {**full.raw, SLIM_KEY: {"format": SLIM_FORMAT, "version": SLIM_VERSION, "kept": prefix or "policy"}}
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        _member(archive, "data", json.dumps(data, indent=4).encode())
        _member(archive, POLICY_MEMBER, tensors.getvalue())
        for name in COPIED_MEMBERS:
            if name in full.members:
                _member(archive, name, full.read_member(name))
    return buffer.getvalue()


def _raw_bytes(tensor: th.Tensor) -> th.Tensor:
    return tensor.detach().contiguous().reshape(-1).view(th.uint8)


def verify_slim(full: ModelFile, slim: ModelFile, n_observations: int = CHECKED_OBSERVATIONS) -> None:
    """Check that ``slim`` is the slim copy of ``full``: marked slim, the same data otherwise, the acting weights
    byte for byte, and the same deterministic actions on ``n_observations`` observations drawn (seeded) from the
    saved observation space.

    :raises SlimConversionError: naming the first difference
    """
    problem = _difference(full, slim, n_observations)
    if problem is not None:
        raise SlimConversionError(f"{full.path}: the slim copy differs from the full file ({problem}); refused")


def _difference(full: ModelFile, slim: ModelFile, n_observations: int) -> str | None:
    if not slim.slim or full.slim:
        return f"kinds {full.kind} -> {slim.kind}, expected full -> slim"
    if {key: value for key, value in slim.raw.items() if key != SLIM_KEY} != full.raw:
        return "its data is not the full file's"
    full_weights, slim_weights = full.policy_weights(), slim.policy_weights()
    if sorted(slim_weights) != sorted(inference_keys(full_weights)):
        return f"it keeps the weights {sorted(slim_weights)[:4]}..., not the acting ones"
    for key, tensor in slim_weights.items():
        other = full_weights[key]
        same = tensor.dtype == other.dtype and tensor.shape == other.shape
        if not (same and th.equal(_raw_bytes(tensor), _raw_bytes(other))):
            return f"tensor {key} is not byte-equal"
    if full.algo is None:
        return f"cannot detect the algorithm of the policy class from {full.policy_module!r} to compare actions"
    algo_class = algorithm_class(full.algo)
    try:
        models = [file.load(algo_class, SavedSpacesEnv(full), device="cpu") for file in (full, slim)]
    except Exception as error:  # weights that do not fit the data: whichever file, the copy cannot be trusted
        return f"a model does not load: {type(error).__name__}: {error}"
    space = full.observation_space
    space.seed(0)
    for number in range(n_observations):
        observation = space.sample()
        actions = [model.predict(observation, deterministic=True)[0] for model in models]
        if not np.array_equal(*actions):
            return f"the actions differ on observation {number}"
    return None


class SavedSpacesEnv(gym.Env):
    """An env of a model file's saved spaces and nothing else, to build its model for ``predict`` without knowing its
    task's arguments (SB3 builds the replay buffer, and HER's wants an env); it cannot step."""

    def __init__(self, file: ModelFile) -> None:
        self.observation_space, self.action_space = file.observation_space, file.action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        raise NotImplementedError("an env of saved spaces only builds a model; it has no task to step")


@dataclass(frozen=True)
class Conversion:
    """One file's conversion: its path, sizes before and after in bytes, and whether it was already slim."""

    path: Path
    before: int
    after: int
    already_slim: bool = False


def convert_file(path: str | os.PathLike) -> Conversion:
    """Replace the full model zip at ``path`` by its slim copy (atomically), once :func:`verify_slim` passed; a slim
    file is left as it is.

    :raises SlimConversionError: the slim copy would differ (``path`` is left untouched)
    :raises ValueError: not a model zip; ``FileNotFoundError``: no such file
    """
    full = ModelFile.open(path)
    if full.slim:
        return Conversion(full.path, len(full.content), len(full.content), already_slim=True)
    content = slim_content(full)
    verify_slim(full, ModelFile.from_bytes(content, full.path))
    atomic_write(full.path, lambda temporary: temporary.write_bytes(content))
    return Conversion(full.path, len(full.content), len(content))
