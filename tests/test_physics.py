"""Contact physics of the scenes: no phantom box contacts, bounded penetration, MuJoCo's log where the user chose."""

import os
import subprocess
import sys

import gymnasium as gym
import mujoco
import pytest

from bimanual_gym import ENV_IDS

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
    """2,000 random steps, every substep: deepest overlap and its 99.9th percentile (``benchmarks/penetration.py``)."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
    from penetration import measure

    result = measure(env_id, 2000, seed=0)
    print(env_id, result)
    assert result["p99_9_mm"] < 10.0 and result["worst_mm"] < 30.0, result
    assert not result["mujoco_warnings"]
