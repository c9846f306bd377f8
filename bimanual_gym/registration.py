"""Registers every bimanual_gym task with Gymnasium (done on ``import bimanual_gym``, without importing MuJoCo).

Each ID gets the episode length of the task it builds, as gymnasium-robotics registers its Fetch tasks with a
:class:`~gymnasium.wrappers.TimeLimit`. The length depends on the constructor arguments (``n_objects``,
``steps_per_object``), so it cannot be a fixed ``max_episode_steps`` of the registration: instead every ID carries
:func:`task_time_limit` as its last wrapper, which ``gym.make`` applies after its own ``TimeLimit``. Hence
``gym.make(id, max_episode_steps=k)`` runs ``k`` steps in both directions (shorter or longer than the task's length)
and ``gym.make(id, n_objects=3)`` runs the task's ``50 x 3``; ``env.spec.max_episode_steps`` reports the length in
both cases. The envs never truncate themselves.
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium.envs.registration import WrapperSpec
from gymnasium.wrappers import TimeLimit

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

#: the IDs whose number of robots is set with ``n_robots`` (2 to 4 mass points; the Fetch scenes have 2 robots)
ROBOT_COUNT_IDS = ("BimanualPointRearrange-v0",)

_TIME_LIMIT = WrapperSpec(name="TaskTimeLimit", entry_point="bimanual_gym.registration:task_time_limit", kwargs={})


def task_time_limit(env: gym.Env) -> gym.Env:
    """Bound an episode by the task's length unless ``gym.make`` was given ``max_episode_steps``.

    :param env: the env as ``gym.make`` has wrapped it so far
    :return: ``env`` itself when it already has a ``TimeLimit`` (whose length then becomes the env's
        ``max_episode_steps``), else ``env`` in a ``TimeLimit`` of ``env.unwrapped.max_episode_steps`` steps
    """
    wrapper = env
    while isinstance(wrapper, gym.Wrapper):
        if isinstance(wrapper, TimeLimit):
            env.unwrapped.max_episode_steps = wrapper._max_episode_steps  # TimeLimit has no public accessor
            return env
        wrapper = wrapper.env
    # Looked up now, not at import: rl_zoo3 replaces gymnasium's TimeLimit with a subclass on import, and a wrapper of
    # the replaced class would no longer pickle (pickle finds classes by module and name).
    return gym.wrappers.TimeLimit(env, env.unwrapped.max_episode_steps)


def register_envs() -> None:
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, additional_wrappers=(_TIME_LIMIT,))
        if env_id not in ENV_IDS:
            ENV_IDS.append(env_id)
