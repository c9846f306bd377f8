"""The cooperative tasks: spring panels really close, the bar really needs both arms, and scripted pairs solve what a
single robot cannot."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from bimanual_gym.metrics import episode_metrics
from bimanual_gym.scripted.cooperate import BarController, BoxController, DoorController

SEEDS = range(8)
CONTROLLERS = {
    "BimanualOpenBoxPlace-v0": BoxController,
    "BimanualPushDoor-v0": DoorController,
    "BimanualPointPushDoor-v0": DoorController,
    "BimanualAdjustBar-v0": BarController,
}


def run(env_id, seed, solo):
    env = gym.make(env_id)
    observation, _ = env.reset(seed=seed)
    controller = CONTROLLERS[env_id](env.unwrapped, observation, solo=solo)
    infos, truncated = [], False
    while not truncated:
        observation, _, _, truncated, info = env.step(controller(observation))
        infos.append(info)
    return env.unwrapped, infos


@pytest.mark.parametrize("env_id", list(CONTROLLERS))
def test_two_robots_solve_and_one_robot_cannot(env_id):
    # "solved": the task's success held at some step (the paper's finish step is defined)
    pair = [episode_metrics(run(env_id, seed, solo=False)[1]).finish_step is not None for seed in SEEDS]
    alone = [episode_metrics(run(env_id, seed, solo=True)[1]).finish_step is not None for seed in SEEDS]
    assert np.mean(pair) >= 0.6, pair
    assert not any(alone), alone


@pytest.mark.parametrize("env_id", ["BimanualOpenBoxPlace-v0", "BimanualPushDoor-v0", "BimanualPointPushDoor-v0"])
def test_spring_panel_closes_by_itself(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    panel = env.task.panel
    env.data.qpos[panel.qpos_adr] = panel.travel  # fully open, then released
    mujoco.mj_forward(env.model, env.data)
    assert env._info(env._observation())["goal_reached"][1]  # the open panel counts as the helper sub-goal
    steps = int(np.ceil(0.5 / env.scene.control_dt))  # documented: closed within 0.5 s
    for _ in range(steps):
        env.step(np.zeros(env.action_space.shape))
    assert panel.opening() < 0.005


def test_informative_reward_counts_the_open_panel():
    env = gym.make("BimanualPushDoor-v0", reward_type="informative").unwrapped
    observation, _ = env.reset(seed=0)
    goal = observation["desired_goal"]
    door_open = observation["achieved_goal"].copy()
    door_open[3:] = goal[3:]
    assert env.compute_reward(door_open, goal, {}) == 1.0  # door open, block not through: 1 of 2 sub-goals
    sparse = gym.make("BimanualPushDoor-v0").unwrapped
    assert sparse.compute_reward(door_open, goal, {}) == 0.0  # sparse: only the block counts
    block_there = goal.copy()
    block_there[3:] = observation["achieved_goal"][3:]
    assert sparse.compute_reward(block_there, goal, {}) == 1.0


def test_one_arm_cannot_lift_the_bar():
    env, infos = run("BimanualAdjustBar-v0", seed=0, solo=True)
    rest = env.scene.table_top + env.task.half_width
    assert any(info["interacting"][0] for info in infos)  # it did reach and push its end
    ends = env.task.achieved_goal().reshape(2, 3)
    assert ends[:, 2].min() < rest + 0.01  # one end still lies on the table
    assert np.all(np.abs(ends[:, :2]) < env.scene.table_size / 2)  # and the bar is still on it


def test_bar_goals_are_one_bar_length_apart():
    env = gym.make("BimanualAdjustBar-v0").unwrapped
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        goals = observation["desired_goal"].reshape(2, 3)
        assert np.linalg.norm(goals[0] - goals[1]) == pytest.approx(env.task.length)
        assert goals[:, 2].min() > env.scene.table_top


@pytest.mark.parametrize(
    ("env_id", "kwargs", "match"),
    [
        ("BimanualPushDoor-v0", dict(stiffness=0.0), "stiffness must be a finite number > 0"),
        ("BimanualOpenBoxPlace-v0", dict(damping=float("nan")), "damping must be a finite number > 0"),
        ("BimanualPointPushDoor-v0", dict(stiffness=-5.0), "stiffness"),
        ("BimanualAdjustBar-v0", dict(mass=0.0), "mass must be a finite number > 0"),
        ("BimanualAdjustBar-v0", dict(length=0.05), r"length must be a finite number in \(0.12, 1\]"),
        ("BimanualAdjustBar-v0", dict(reward_type="shaped"), "reward_type must be one of"),
    ],
)
def test_bad_arguments_of_the_cooperative_tasks(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)
