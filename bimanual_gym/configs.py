"""CPU-sized configurations of the registered tasks, for the reproduction study (``studies/cpu_repro.yaml``).

Each function returns keyword arguments for ``gym.make(env_id, **kwargs)`` of the registered env named in its
docstring: configurations, not new physics. The geometry was fixed from the tasks' mechanics before any training run
and checked with the scripted two-robot controllers (:mod:`bimanual_gym.scripted`) over 40 seeded episodes (seeds
1000-1039). On the current envs (measured 2026-12-14):

* ``point_rearrange_kwargs(2)``: the scripted pair solves 39/40 episodes; first success at step 26 on average, 52 at
  most, within the 60-step episode. The same geometry with 1 / 3 / 4 discs (the transfer evaluations): 40/40, 15/40
  and 9/40 within 30, 90 and 120 steps.
* ``point_push_door_kwargs()``: the door opened in every episode; the scripted pair pushes the disc through in 22/40
  (first success at step 60 on average, 95 at most) within the task's default 100 steps. A lone robot never succeeds
  (``tests/test_cooperation.py``).
* ``fetch_rearrange_kwargs(1)`` (measured 2026-12-17, fixed before any training run on it): the scripted
  pick-and-place pair solves 35/40 episodes; first success at step 33 on average, 48 at most, within the 50-step
  episode.

History: when the geometry was fixed (2026-12-13, before the reliability fixes that keep disc starts clear of the
points and changed contact settings) the same check gave 40/40 (step 23 on average), 40/40, 21/40, 10/40 and door
20/40; then, longer episodes added nothing (40/40 at 200 steps for 2 discs, 24/40 and 18/40 with 100 steps per disc
for 3 and 4, door 20/40 with 300 steps), so the crowded 12 cm circle, not the episode length, makes 3-4 discs hard.

Reproduce the check with :func:`scripted_check`, e.g. ``scripted_check(*config_kwargs("point_rearrange", 3))``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: ``BimanualPointRearrange-v0`` with a small circle for objects and goals and small start squares: the geometry of
#: ``sb3_dair.cpu_env_kwargs()`` (which is this with one disc), shared by every object count of the study
POINT_REARRANGE_SCENE: dict[str, Any] = dict(object_radius=0.12, gripper_init_size=0.1, gripper_init_offset=0.12)
#: episode steps per disc of the CPU-sized Rearrange (paper: 50)
POINT_REARRANGE_STEPS_PER_OBJECT = 30
#: episode steps per block of the CPU-sized Fetch Rearrange (the paper's)
FETCH_REARRANGE_STEPS_PER_OBJECT = 50


def point_rearrange_kwargs(n_objects: int = 2) -> dict[str, Any]:
    """``BimanualPointRearrange-v0`` with ``n_objects`` discs in a 12 cm circle (paper: 20 cm), each point starting
    in a 10 cm square centred 12 cm from the table centre on its side, 30 steps per disc (paper: 50); sparse reward,
    5 cm success threshold. Trained with 2 discs, evaluated with 1 to 4 (transfer).

    :param n_objects: number of discs
    """
    if isinstance(n_objects, bool) or not isinstance(n_objects, int) or n_objects < 1:
        raise ValueError(f"n_objects must be an int >= 1, got {n_objects!r}")
    return dict(
        n_objects=n_objects,
        steps_per_object=POINT_REARRANGE_STEPS_PER_OBJECT,
        scene_kwargs=dict(POINT_REARRANGE_SCENE),
    )


def point_rearrange_2disc_kwargs() -> dict[str, Any]:
    """Task (a) of the study: :func:`point_rearrange_kwargs` with 2 discs (60-step episodes)."""
    return point_rearrange_kwargs(2)


def fetch_rearrange_kwargs(n_objects: int = 1) -> dict[str, Any]:
    """``BimanualRearrange-v0`` (two Fetch robots) in the CPU-sized scene of :func:`point_rearrange_kwargs`: blocks
    and goals in a 12 cm circle on the table, each gripper starting in a 10 cm square centred 12 cm from the table
    centre on its side, at the default 12 cm above the table; the paper's 50 steps per block; sparse reward, 5 cm
    success threshold. The smallest Fetch setting of the study (the stretch goal), with one block by default.

    :param n_objects: number of blocks
    """
    return dict(point_rearrange_kwargs(n_objects), steps_per_object=FETCH_REARRANGE_STEPS_PER_OBJECT)


def point_push_door_kwargs() -> dict[str, Any]:
    """Task (b) of the study: ``BimanualPointPushDoor-v0`` with the informative reward (+1 for the disc at its goal,
    +1 for the door held open), the default geometry and its 100-step episodes. A wall with a spring-loaded sliding
    door splits the table; the disc starts on one side and its goal is on the other, so one point must hold the door
    open while the other pushes the disc through. Success is the disc at its goal (the door does not count)."""
    return dict(reward_type="informative")


#: the configurations a study file may name, with their env IDs
CONFIGS: dict[str, tuple[str, Callable[..., dict[str, Any]]]] = {
    "point_rearrange": ("BimanualPointRearrange-v0", point_rearrange_kwargs),
    "point_push_door": ("BimanualPointPushDoor-v0", point_push_door_kwargs),
    "fetch_rearrange": ("BimanualRearrange-v0", fetch_rearrange_kwargs),
}
#: the configurations whose number of objects a study sets (``n_objects``, curriculum, transfer)
OBJECT_COUNT_CONFIGS = ("point_rearrange", "fetch_rearrange")


def config_kwargs(name: str, n_objects: int | None = None) -> tuple[str, dict[str, Any]]:
    """The env ID and ``gym.make`` keyword arguments of the configuration ``name`` (see :data:`CONFIGS`).

    :param name: a key of :data:`CONFIGS`
    :param n_objects: number of objects, for the configurations that take one (``None``: the configuration's default)
    """
    if name not in CONFIGS:
        raise ValueError(f"unknown task configuration {name!r}; choose one of {sorted(CONFIGS)}")
    env_id, factory = CONFIGS[name]
    if n_objects is None:
        return env_id, factory()
    if name not in OBJECT_COUNT_CONFIGS:
        raise ValueError(f"task configuration {name!r} has a fixed number of objects; do not give n_objects")
    return env_id, factory(n_objects)


def scripted_check(env_id: str, kwargs: dict[str, Any], episodes: int = 40, seed: int = 1000) -> dict[str, Any]:
    """Play ``episodes`` seeded episodes of the scripted two-robot controller on ``gym.make(env_id, **kwargs)``.

    :return: :func:`bimanual_gym.metrics.summarize` of them, plus ``finish_step_max``
    """
    import gymnasium as gym

    from bimanual_gym.metrics import episode_metrics, summarize
    from bimanual_gym.scripted import make_controller

    env = gym.make(env_id, **kwargs)
    episodes_metrics = []
    for episode in range(episodes):
        observation, _ = env.reset(seed=seed + episode)
        controller = make_controller(env.unwrapped, observation)
        infos, truncated = [], False
        while not truncated:
            observation, _, _, truncated, info = env.step(controller(observation))
            infos.append(info)
        episodes_metrics.append(episode_metrics(infos))
    env.close()
    finishes = [e.finish_step for e in episodes_metrics if e.finish_step is not None]
    return {**summarize(episodes_metrics), "finish_step_max": max(finishes) if finishes else None}
