"""Transfer a trained DAIR model to the same task with a different number of interaction regions (objects).

The DAIR networks have no parameter that depends on ``M`` (one shared region encoder, attention over any number of
entities), so a model trained with ``M`` objects runs unchanged with ``M'`` objects: the paper's 2->3, 3->4 and 3->8
Rearrange / Stack Tower and 2->4 two-towers settings. Everything else (agents, entity widths, action space) must match.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium import spaces
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv

from bimanual_gym.layout import EntityLayout
from sb3_dair.dair.sac import SAC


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


def transfer(path: str, env: GymEnv | str, device: str = "auto", **kwargs: Any) -> SAC:
    """Load a :class:`sb3_dair.SAC` model saved with ``M`` objects onto ``env`` with ``M'`` objects.

    The weights, optimiser states and temperatures are loaded; the replay buffer starts empty (it is not part of the
    zip; its transitions would have the old width). Continue training (curriculum) with ``model.learn(...)``.

    :param path: path of the saved model (``model.save(path)``)
    :param env: the target env (an env id, a gymnasium env or a VecEnv)
    :param device: device of the loaded model
    :param kwargs: other arguments of :meth:`stable_baselines3.SAC.load` (e.g. ``custom_objects``)
    :return: the model, bound to ``env``
    :raises ValueError: when the task layout (agents, entity widths, action space) differs
    """
    if isinstance(env, str):
        env = gym.make(env)
    data, _, _ = load_from_zip_file(path, device=device, load_data=True)
    assert data is not None
    check_transferable(data["observation_space"], data["action_space"], env.observation_space, env.action_space)
    custom_objects = {**kwargs.pop("custom_objects", {}), "observation_space": env.observation_space}
    return SAC.load(path, env=env, device=device, custom_objects=custom_objects, **kwargs)
