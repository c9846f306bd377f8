"""Atomic files and resumable training checkpoints (model + replay buffer + VecNormalize statistics + run state).

A checkpoint is a directory ``ckpt-<steps>/`` written completely first; then ``checkpoint.json``, which names it and
holds the run state, is replaced atomically (temp file + ``os.replace``); only then is the previous checkpoint
directory removed. A run killed at any moment therefore leaves either the old or the new checkpoint, never a mixture
of a model from one step count and a replay buffer from another.
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

#: a finished run's record, and a failed run's (in the run's folder)
RESULT_FILE, FAILED_FILE = "result.json", "failed.json"

STATE_FILE = "checkpoint.json"


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temp file in the same folder and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temp, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temp file in the same folder and ``os.replace``."""
    atomic_write_bytes(path, text.encode("utf-8"))


def json_text(data: Any) -> str:
    """``data`` as strict JSON (no NaN; numpy scalars as numbers), indented."""
    return json.dumps(data, indent=2, allow_nan=False, default=_json_default) + "\n"


def atomic_write_json(path: str | Path, data: Any) -> None:
    atomic_write_text(path, json_text(data))


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"not JSON serialisable: {value!r}")


def save_checkpoint(model: BaseAlgorithm, folder: str | Path, state: dict[str, Any]) -> Path:
    """Write a checkpoint of ``model`` (with its replay buffer and VecNormalize statistics, if any) and ``state``
    into ``folder``; returns the checkpoint directory."""
    folder = Path(folder)
    steps = int(model.num_timesteps)
    directory = folder / f"ckpt-{steps}"
    if directory.exists():
        shutil.rmtree(directory)  # left by a run killed while writing it: never referenced by checkpoint.json
    directory.mkdir(parents=True)
    model.save(directory / "model.zip")
    if isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
        model.save_replay_buffer(directory / "replay_buffer.pkl")
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        vec_normalize.save(str(directory / "vecnormalize.pkl"))
    previous = read_checkpoint(folder)
    atomic_write_json(folder / STATE_FILE, {**state, "num_timesteps": steps, "directory": directory.name})
    if previous is not None and previous["directory"] != directory.name:
        shutil.rmtree(folder / previous["directory"], ignore_errors=True)
    return directory


def read_checkpoint(folder: str | Path) -> dict[str, Any] | None:
    """The state of the last complete checkpoint in ``folder`` (with ``directory``), or ``None``."""
    path = Path(folder) / STATE_FILE
    if not path.is_file():
        return None
    state = json.loads(path.read_text())
    if not (Path(folder) / state["directory"] / "model.zip").is_file():
        raise FileNotFoundError(f"{path} names {state['directory']}/model.zip, which is missing")
    return state


def load_checkpoint(
    algorithm: type[BaseAlgorithm], folder: str | Path, env: Any, device: str = "cpu", **kwargs: Any
) -> tuple[BaseAlgorithm, dict[str, Any]]:
    """Load the last checkpoint of ``folder`` onto ``env``: the model with its replay buffer (the interrupted
    episode is truncated) and VecNormalize statistics; the env is reset on the next ``learn``."""
    state = read_checkpoint(folder)
    if state is None:
        raise FileNotFoundError(f"no checkpoint in {folder}")
    directory = Path(folder) / state["directory"]
    if (directory / "vecnormalize.pkl").is_file():
        from stable_baselines3.common.vec_env import VecNormalize

        env = VecNormalize.load(str(directory / "vecnormalize.pkl"), env)
    model = algorithm.load(directory / "model.zip", env=env, device=device, **kwargs)
    if isinstance(model, OffPolicyAlgorithm) and (directory / "replay_buffer.pkl").is_file():
        with warnings.catch_warnings():
            # HER's warning is for resuming in the same episode; the env restarts here, so truncating is right.
            warnings.filterwarnings("ignore", message="The last trajectory in the replay buffer will be truncated")
            model.load_replay_buffer(directory / "replay_buffer.pkl", truncate_last_traj=True)
    model._last_obs = None  # type: ignore[assignment]  # the env restarts: begin a new episode
    return model, state


def remove_checkpoints(folder: str | Path) -> None:
    """Delete the checkpoints of a finished run (replay buffers are large and no longer needed)."""
    folder = Path(folder)
    (folder / STATE_FILE).unlink(missing_ok=True)
    for directory in folder.glob("ckpt-*"):
        shutil.rmtree(directory, ignore_errors=True)
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
