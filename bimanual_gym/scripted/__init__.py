"""Scripted controllers that solve the tasks with privileged state: for tests, demos and sanity checks."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bimanual_gym.env import BimanualEnv
from bimanual_gym.scripted.cooperate import BarController, BoxController, DoorController
from bimanual_gym.scripted.pick_place import PickPlaceController
from bimanual_gym.scripted.push import PushController
from bimanual_gym.tasks.adjust_bar import AdjustBar
from bimanual_gym.tasks.open_box import OpenBoxPlace
from bimanual_gym.tasks.push_door import PushDoor
from bimanual_gym.tasks.stack_tower import StackTower

_COOPERATIVE = {PushDoor: DoorController, OpenBoxPlace: BoxController, AdjustBar: BarController}


def make_controller(env: BimanualEnv, observation: dict) -> Callable[[dict], np.ndarray]:
    """The scripted two-robot controller for ``env``'s task, built from the first observation of an episode."""
    for task_class, controller_class in _COOPERATIVE.items():
        if isinstance(env.task, task_class):
            return controller_class(env, observation)
    if env.scene.capabilities.planar:  # mass points push; Fetch arms pick and place
        return PushController.split_by_side(env, observation)
    return PickPlaceController.split_by_side(env, observation, stack=isinstance(env.task, StackTower))


__all__ = [
    "BarController",
    "BoxController",
    "DoorController",
    "PickPlaceController",
    "PushController",
    "make_controller",
]
