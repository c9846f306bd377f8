"""Loading a saved model onto the same task with another number of interaction regions (objects), for an algorithm
whose networks have no parameter that depends on that number (DAIR's entity attention).

The algorithm class is an argument: :class:`sb3_dair.SAC` (``SAC.load_transfer``) and :func:`sb3_dair.transfer`
both load through :func:`load_transferred`, which therefore imports neither.
"""

from __future__ import annotations

import os
from typing import Any, TypeVar

import gymnasium as gym
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.type_aliases import GymEnv

from bimanual_gym.layout import EntityLayout
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.task_record import check_task

AlgoT = TypeVar("AlgoT", bound=BaseAlgorithm)


def check_transferable(
    source_obs: spaces.Space, source_action: spaces.Space, target_obs: spaces.Space, target_action: spaces.Space
) -> None:
    """Raise a ``ValueError`` naming every difference other than the number of regions ``M``."""
    source, target = EntityLayout.from_space(source_obs), EntityLayout.from_space(target_obs)
    fields = ("n_robots", "robot_dim", "region_state_dim", "goal_dim")
    problems = [
        f"{name}: model {getattr(source, name)}, env {getattr(target, name)}"
        for name in fields
        if getattr(source, name) != getattr(target, name)
    ]
    if source_action != target_action:
        problems.append(f"action space: model {source_action}, env {target_action}")
    if problems:
        raise ValueError(
            "cannot transfer: the env is not the model's task with another number of objects ("
            + "; ".join(problems)
            + "). Only the number of interaction regions M may differ."
        )


def load_transferred(
    algo_class: type[AlgoT],
    path: str | os.PathLike | ModelFile,
    env: GymEnv | str,
    allow_other_task: bool = False,
    **kwargs: Any,
) -> AlgoT:
    """Load a model of ``algo_class`` saved with ``M`` objects onto ``env`` with ``M'`` objects: what
    :func:`sb3_dair.dair.transfer.transfer` does for :class:`sb3_dair.SAC`, with its arguments (``trust_model``,
    ``device`` and the others in ``kwargs`` go to :meth:`sb3_dair.tools.model_zip.ModelFile.load`). ``path`` may be
    a :class:`~sb3_dair.tools.model_zip.ModelFile` already read, e.g. a model held in memory, and a slim file: its
    model acts, but does not train."""
    if isinstance(env, str):
        env = gym.make(env)
    file = ModelFile.open(path)
    check_transferable(file.observation_space, file.action_space, env.observation_space, env.action_space)
    check_task(file.raw, env, file.path, allow_other_task)
    custom_objects = {**kwargs.pop("custom_objects", {}), "observation_space": env.observation_space}
    return file.load(algo_class, env, custom_objects=custom_objects, **kwargs)  # type: ignore[return-value]
