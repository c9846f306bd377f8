"""A robot-only MuJoCo spec of the Fetch arm, built from the model files that gymnasium-robotics ships.

gymnasium-robotics' ``robot.xml`` is an include fragment whose names carry a fixed ``robot0:`` prefix and whose
gripper actuators live in the task files, so it cannot be attached twice as it is. We wrap it in a small MJCF
string, strip the fixed prefix (the scene attaches each copy under its own prefix), drop the skybox and the
base slide joints (our bases are fixed by the scene, the slides only cost solver time), and add the two
gripper-finger position actuators exactly as the Fetch task files declare them.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco


def _fetch_assets() -> Path:
    # find_spec locates the installed package without running its __init__, which registers (and warns about) every
    # gymnasium-robotics env.
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("the Fetch scenes read gymnasium-robotics' Fetch model files: pip install gymnasium-robotics")
    return Path(next(iter(spec.submodule_search_locations))) / "envs" / "assets"


FETCH_ASSETS = _fetch_assets()

_FIXED_PREFIX = "robot0:"

_WRAPPER = """<mujoco>
  <compiler angle="radian" coordinate="local" meshdir="{assets}/stls/fetch" texturedir="{assets}/textures"/>
  <include file="{assets}/fetch/shared.xml"/>
  <worldbody><include file="{assets}/fetch/robot.xml"/></worldbody>
  <actuator>
    <position ctrllimited="true" ctrlrange="0 0.2" joint="robot0:l_gripper_finger_joint" kp="30000"
              name="robot0:l_gripper_finger_joint" user="1"/>
    <position ctrllimited="true" ctrlrange="0 0.2" joint="robot0:r_gripper_finger_joint" kp="30000"
              name="robot0:r_gripper_finger_joint" user="1"/>
  </actuator>
</mujoco>"""

# Position of ``base_link`` inside robot.xml; the scene subtracts it so that a robot's base lands where asked.
BASE_OFFSET = (0.2869, 0.2641, 0.0)

ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "upperarm_roll_joint",
    "elbow_flex_joint",
    "forearm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
)
FINGER_JOINTS = ("r_gripper_finger_joint", "l_gripper_finger_joint")
GRIPPER_BODIES = ("gripper_link", "r_gripper_finger_link", "l_gripper_finger_link")


def _strip(name: str) -> str:
    return name.replace(_FIXED_PREFIX, "") if name else name


def fetch_robot_spec() -> mujoco.MjSpec:
    """A fresh spec of one Fetch robot (a new object on every call: MuJoCo refuses to attach one spec twice)."""
    spec = mujoco.MjSpec.from_string(_WRAPPER.format(assets=FETCH_ASSETS.as_posix()))
    # Renaming an element does not update the references to it, so references are renamed alongside.
    for elements in (spec.bodies, spec.joints, spec.geoms, spec.sites, spec.actuators, spec.cameras):
        for element in elements:
            element.name = _strip(element.name)
    for actuator in spec.actuators:
        actuator.target = _strip(actuator.target)
    for equality in spec.equalities:
        equality.name1, equality.name2 = _strip(equality.name1), _strip(equality.name2)
    for exclude in spec.excludes:
        exclude.bodyname1, exclude.bodyname2 = _strip(exclude.bodyname1), _strip(exclude.bodyname2)
    for texture in list(spec.textures):
        if texture.name == "":  # the skybox; the scene has its own
            spec.delete(texture)
    for geom in list(spec.body("mocap").geoms):  # metre-long guide lines around the mocap, in every render
        spec.delete(geom)
    for joint in list(spec.joints):
        if joint.name.startswith("slide"):
            spec.delete(joint)
    return spec
