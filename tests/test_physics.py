"""Contact physics of the scenes: no phantom box contacts, bounded penetration, MuJoCo's log where the user chose."""

import copy
import os
import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from bimanual_gym import ENV_IDS
from bimanual_gym.robots.base import RobotGroup

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
from penetration import PenetrationProbe, measure

BOX = mujoco.mjtGeom.mjGEOM_BOX


@pytest.mark.parametrize("env_id", ["BimanualPushDoor-v0", "BimanualOpenBoxPlace-v0", "BimanualPointRearrange-v0"])
def test_reported_contact_depths_are_real(env_id):
    """Every contact's depth agrees with the exact distance of its two geoms (MuJoCo 3.3's box-box collider reported
    fingers 80-160 mm inside a table or panel they were 1 mm from)."""
    env = gym.make(env_id).unwrapped
    model, data = env.model, env.data
    assert not any(model.geom_type[g] == BOX and (model.geom_contype[g] or model.geom_conaffinity[g])
                   for g in range(model.ngeom))  # fmt: skip
    env.reset(seed=0)
    env.action_space.seed(0)
    checked = 0
    for _ in range(100):
        env.step(env.action_space.sample())
        for contact in data.contact[: data.ncon]:
            exact = mujoco.mj_geomDistance(model, data, contact.geom[0], contact.geom[1], 0.1, None)
            assert contact.dist > exact - 2e-3, (model.geom(contact.geom[0]).name, contact.dist, exact)
            checked += 1
    assert checked > 0


def _steer(env, robot, target, grip):
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[:3] = np.clip((target - robot.end_effector_position()) * 20, -1.0, 1.0)
    action[3] = grip
    return action


def test_gripper_driven_down_onto_a_block_stays_within_a_centimetre():
    """Fetch's mocap weld pushes with practically unbounded force: driven straight down onto a block lying on the
    table, the closed fingers pressed it 52-59 mm into the table before the contact push limit."""
    env = gym.make("BimanualRearrange-v0", n_objects=1).unwrapped
    observation, _ = env.reset(seed=0)
    robot, block = env.robots[0], observation["achieved_goal"][:3]
    above = block + np.array([0.0, 0.0, 0.1])
    for _ in range(30):
        env.step(_steer(env, robot, above, grip=-1.0))
    assert np.allclose(robot.end_effector_position(), above, atol=5e-3)
    probe = PenetrationProbe(env.model)
    down = np.zeros(env.action_space.shape, dtype=np.float32)
    down[2], down[3] = -1.0, -1.0
    mujoco.set_mjcb_control(probe)
    try:
        for _ in range(15):
            env.step(down)
    finally:
        mujoco.set_mjcb_control(None)
    depth, pair, _ = probe.worst
    assert "object0" in pair and depth < 0.01, (pair, depth)


def test_fetch_group_steps_exactly_as_the_per_robot_loop():
    """The vectorised contact push limit computes what each arm's own does, through presses where it engages."""
    grouped, looped = (gym.make("BimanualRearrange-v0", n_objects=1).unwrapped for _ in range(2))
    looped.robot_group = RobotGroup(looped.robots)
    for env in (grouped, looped):
        observation, _ = env.reset(seed=0)
        robot, above = env.robots[0], observation["achieved_goal"][:3] + np.array([0.0, 0.0, 0.1])
        for _ in range(30):
            env.step(_steer(env, robot, above, grip=-1.0))
        down = np.zeros(env.action_space.shape, dtype=np.float32)
        down[2] = down[3] = down[6] = -1.0
        for _ in range(15):
            env.step(down)
    assert np.array_equal(grouped.data.qpos, looped.data.qpos)
    assert np.array_equal(grouped.data.mocap_pos, looped.data.mocap_pos)


def test_free_motion_is_fetchs_own():
    """Without a contact of the hands the limit changes nothing: the step is MuJoCo's plain substeps."""
    env = gym.make("BimanualRearrange-v0").unwrapped
    env.reset(seed=0)
    env.robot_group.set_actions(np.array([0.5, -0.3, 0.8, 1.0, -0.6, 0.2, 0.7, -1.0]))
    hands = np.concatenate([robot.gripper_geom_ids for robot in env.robots])
    assert not np.isin(env.data.contact.geom[: env.data.ncon], hands).any()
    twin = copy.copy(env.data)
    mujoco.mj_step(env.model, twin, nstep=env.scene.n_substeps)
    env.robot_group.simulate(env.scene.n_substeps)
    assert np.array_equal(env.data.qpos, twin.qpos) and np.array_equal(env.data.mocap_pos, twin.mocap_pos)


def test_mujoco_warnings_go_to_the_chosen_file(tmp_path):
    log = tmp_path / "mujoco.log"
    script = (
        "import numpy as np, gymnasium as gym, bimanual_gym, mujoco\n"
        "env = gym.make('BimanualPointRearrange-v0').unwrapped\n"
        "env.reset(seed=0)\n"
        "env.data.qvel[0] = np.nan\n"
        "mujoco.mj_step(env.model, env.data)\n"
        "print(env.data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number)\n"
    )
    run = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, check=True,
                         env={**os.environ, "BIMANUAL_GYM_MUJOCO_LOG": str(log)})  # fmt: skip
    assert run.stdout.split()[-1] == "1"
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "Nan, Inf or huge value in QVEL" in log.read_text()
    assert "MuJoCo: Nan, Inf or huge value in QVEL" in run.stderr  # the bimanual_gym.mujoco logger


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_penetration_over_random_steps(env_id):
    """2,000 random steps, every substep: the deepest overlap stays under 1 cm (``benchmarks/penetration.py``)."""
    result = measure(env_id, 2000, seed=0)
    print(env_id, result)
    assert result["worst_mm"] < 10.0, result  # the target
    assert not result["mujoco_warnings"]
