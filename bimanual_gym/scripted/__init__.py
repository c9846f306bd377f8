"""Scripted controllers that solve the tasks with privileged state: for tests, demos and sanity checks."""

from __future__ import annotations

from bimanual_gym.env import BimanualEnv
from bimanual_gym.scripted.pick_place import PickPlaceController
from bimanual_gym.scripted.push import PushController
from bimanual_gym.tasks.stack_tower import StackTower


def make_controller(env: BimanualEnv, observation: dict):
    """The scripted controller for ``env``'s task, built from the first observation of an episode."""
    if env.scene.goal_dim == 2:
        return PushController.split_by_side(env, observation)
    return PickPlaceController.split_by_side(env, observation, stack=isinstance(env.task, StackTower))


__all__ = ["PickPlaceController", "PushController", "make_controller"]
