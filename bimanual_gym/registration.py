"""Registers every bimanual_gym task with Gymnasium (done on ``import bimanual_gym``)."""

from __future__ import annotations

import gymnasium as gym

#: registered IDs, in the order the tests and benchmarks report them
ENV_IDS: list[str] = []

_ENTRY_POINTS = {
    "BimanualRearrange-v0": "bimanual_gym.envs:BimanualRearrangeEnv",
    "BimanualStackTower-v0": "bimanual_gym.envs:BimanualStackTowerEnv",
    "BimanualPointRearrange-v0": "bimanual_gym.envs:BimanualPointRearrangeEnv",
    "BimanualOpenBoxPlace-v0": "bimanual_gym.envs:BimanualOpenBoxPlaceEnv",
    "BimanualPushDoor-v0": "bimanual_gym.envs:BimanualPushDoorEnv",
    "BimanualAdjustBar-v0": "bimanual_gym.envs:BimanualAdjustBarEnv",
    "BimanualPointPushDoor-v0": "bimanual_gym.envs:BimanualPointPushDoorEnv",
}

#: the IDs whose number of objects is set with ``n_objects``
OBJECT_COUNT_IDS = ("BimanualRearrange-v0", "BimanualStackTower-v0", "BimanualPointRearrange-v0")


def register_envs() -> None:
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            # No max_episode_steps here: the length depends on n_objects, so each env truncates itself.
            gym.register(id=env_id, entry_point=entry_point)
        if env_id not in ENV_IDS:
            ENV_IDS.append(env_id)
