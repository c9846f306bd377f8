"""Scripted controllers solve the tasks: the physics, the success detection and the contact signals are real."""

import gymnasium as gym
import numpy as np
import pytest

from bimanual_gym.metrics import episode_metrics
from bimanual_gym.scripted import make_controller

SEEDS = range(10)


def scripted_episode(env_id, n_objects, seed, **kwargs):
    env = gym.make(env_id, n_objects=n_objects, **kwargs)
    observation, _ = env.reset(seed=seed)
    controller = make_controller(env.unwrapped, observation)
    infos, truncated = [], False
    while not truncated:
        observation, _, _, truncated, info = env.step(controller(observation))
        infos.append(info)
    return controller, infos


@pytest.mark.parametrize(
    ("env_id", "n_objects", "kwargs", "min_success"),
    [
        ("BimanualRearrange-v0", 2, {}, 0.8),
        ("BimanualStackTower-v0", 2, {}, 0.7),
        ("BimanualStackTower-v0", 4, {"n_towers": 2}, 0.5),
        ("BimanualPointRearrange-v0", 2, {}, 0.8),
    ],
)
def test_scripted_controller_solves_task(env_id, n_objects, kwargs, min_success):
    results = [episode_metrics(scripted_episode(env_id, n_objects, seed, **kwargs)[1]) for seed in SEEDS]
    assert np.mean([r.success for r in results]) >= min_success
    # both robots did part of the work, and successful episodes finished before the time limit
    assert all(r.domination is not None and r.domination < 1.0 for r in results if r.success)
    assert all(r.finish_step <= r.length for r in results if r.success)


def test_interaction_flags_fire_on_the_arm_that_handles_the_object():
    controller, infos = scripted_episode("BimanualRearrange-v0", 2, seed=0)
    contact = np.any([info["gripper_region_contact"] for info in infos], axis=0)
    jobs = {arm: [job.index for job in queue] for arm, queue in enumerate(controller.queues)}
    assert not any(jobs.values())  # every job done
    touched = np.sum([info["gripper_region_contact"] for info in infos], axis=0)
    for arm in (0, 1):
        assert contact[arm].any()
        flags = [info["interacting"][arm] for info in infos]
        assert flags == [info["gripper_region_contact"][arm].any() for info in infos]
    # each arm carried a different block: its contact count dominates on its own block
    assert touched[0].argmax() != touched[1].argmax()


def test_idle_arm_never_interacts():
    env = gym.make("BimanualPointRearrange-v0", n_objects=2)
    observation, _ = env.reset(seed=0)
    controller = make_controller(env.unwrapped, observation)
    infos, truncated = [], False
    while not truncated:
        action = controller(observation)
        action[2:] = 0.0  # robot 1 keeps still
        observation, _, _, truncated, info = env.step(action)
        infos.append(info)
    metrics = episode_metrics(infos)
    assert not any(info["interacting"][1] for info in infos)
    assert metrics.domination == 1.0
