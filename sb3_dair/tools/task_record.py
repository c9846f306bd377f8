"""The task a model was trained on, recorded in its saved data.

Models saved by :class:`sb3_dair.SAC` and :class:`sb3_dair.MADDPG` (:class:`RemembersTask`), and every model trained
through the zoo launcher or the curriculum (:func:`remember_task`), record the env they were trained on in their data
(:data:`TASK_KEY`: env ID, env and task class, whether the env was wrapped in ``VecNormalize``, the train frequency);
:func:`check_task` refuses to run such a model on another task unless ``allow_other_task=True``
(``--allow-other-task``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.type_aliases import TrainFreq
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

#: the data key of the training task (see :func:`task_record`)
TASK_KEY = "trained_task"


def _first_env(env: gym.Env | VecEnv) -> gym.Env | None:
    while isinstance(env, VecEnv):
        if hasattr(env, "envs"):  # DummyVecEnv: the env itself, in this process
            env = env.envs[0]
        elif hasattr(env, "venv"):
            env = env.venv
        else:
            return None  # a subprocess env: the record keeps the env ID only
    return env


def _is_normalized(env: Any) -> bool:
    while env is not None:
        if isinstance(env, VecNormalize):
            return True
        env = getattr(env, "venv", None)
    return False


def task_record(env: gym.Env | VecEnv, train_freq: Any = None) -> dict[str, Any] | None:
    """The JSON record of the task ``env`` runs: env ID, env and task classes, VecNormalize (``None`` if unknown)."""
    if isinstance(env, VecEnv):
        specs = env.get_attr("spec")
        spec = specs[0] if specs else None
    else:
        spec = env.spec
    first = _first_env(env)
    unwrapped = first.unwrapped if first is not None else None
    task = getattr(unwrapped, "task", None)
    if spec is None and unwrapped is None:
        return None
    record = {
        "env_id": None if spec is None else spec.id,
        "env_class": None if unwrapped is None else f"{type(unwrapped).__module__}.{type(unwrapped).__qualname__}",
        "task_class": None if task is None else f"{type(task).__module__}.{type(task).__qualname__}",
        "vec_normalize": _is_normalized(env),
    }
    if isinstance(train_freq, TrainFreq):
        record["train_freq"] = [int(train_freq.frequency), train_freq.unit.value]
    return record


def remember_task(model: BaseAlgorithm) -> None:
    """Record the task of ``model.env`` in the model (saved with it, see :data:`TASK_KEY`); keeps the old record
    when the model has no env."""
    if model.env is not None and (record := task_record(model.env, getattr(model, "train_freq", None))):
        setattr(model, TASK_KEY, record)


def check_task(raw: Mapping[str, Any], env: gym.Env | VecEnv, path: Any, allow_other_task: bool = False) -> None:
    """Refuse a model trained on another task than ``env``'s (the number of objects may differ).

    :param raw: the model's raw data (:func:`read_raw_data`)
    :param allow_other_task: run it anyway (``--allow-other-task``)
    :raises ValueError: the model's recorded env ID or task class differs from the env's
    """
    saved, current = raw.get(TASK_KEY), task_record(env)
    if not isinstance(saved, dict):
        warnings.warn(
            f"{path} does not record the task it was trained on (saved by an older version or by another library): "
            "cannot check that it belongs to this env",
            stacklevel=3,
        )
        return
    if current is None:
        return
    differences = [
        f"{key} {saved.get(key)!r} (env: {current[key]!r})"
        for key in ("env_id", "task_class")
        if saved.get(key) is not None and current[key] is not None and saved.get(key) != current[key]
    ]
    if differences and not allow_other_task:
        raise ValueError(
            f"{path} was trained on another task: {'; '.join(differences)}. Its observations have the same layout "
            "but mean something else; pass --allow-other-task (allow_other_task=True) to run it there anyway"
        )


class RemembersTask:
    """Mixin of an SB3 algorithm class whose ``save`` records the task of the model's env (:func:`remember_task`),
    so that loaders can refuse to run the model on another task (:func:`check_task`)."""

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        remember_task(self)  # type: ignore[arg-type]
        super().save(path, exclude, include)  # type: ignore[misc]
