"""A planar mass point: the cheap stand-in for a Fetch arm in the mass-point tasks."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from bimanual_gym.robots.base import Robot, RobotGroup
from bimanual_gym.views import DataViews, flat_index

MjArrays = mujoco.MjData | DataViews


class PointMass(Robot):
    """A sphere moving on the table plane on two slide joints, driven by position actuators.

    Action ``[dx, dy]`` in ``[-1, 1]``: the position target moves by ``action * 0.05`` m from the current position,
    the planar analogue of Fetch's end-effector delta control. Entity state (4 values): position (2) and
    velocity x dt (2).

    :param name: element prefix in the compiled model
    :param height: height of the plane the point moves on
    :param radius: sphere radius (m)
    :param control_dt: duration of one env step, for the velocity scaling
    :param rgba: colour
    """

    action_dim = 2
    state_dim = 4
    position_scale = 0.05
    mass = 1.0
    # Critically damped position servo with a ~30 ms time constant: close to the lag of Fetch's mocap weld.
    kp = 1000.0

    def __init__(
        self,
        name: str,
        height: float,
        radius: float = 0.025,
        control_dt: float = 0.04,
        rgba: tuple[float, float, float, float] = (0.1, 0.4, 0.9, 1.0),
    ) -> None:
        super().__init__(name)
        self.height, self.radius, self.control_dt, self.rgba = height, radius, control_dt, rgba

    def attach(self, spec: mujoco.MjSpec) -> None:
        p = self.prefix
        body = spec.worldbody.add_body(name=p + "point", pos=[0.0, 0.0, self.height])
        for axis_name, axis in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
            body.add_joint(name=p + axis_name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
            actuator = spec.add_actuator(name=p + axis_name, target=p + axis_name)
            actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
            actuator.set_to_position(kp=self.kp, kv=2.0 * np.sqrt(self.kp * self.mass))
        body.add_geom(
            name=p + "point", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.radius, 0, 0], mass=self.mass,
            rgba=list(self.rgba), contype=1, conaffinity=1,
        )  # fmt: skip

    def gripper_body_names(self) -> tuple[str, ...]:
        return (self.prefix + "point",)

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().bind(model, data)
        self.qpos = np.array([model.joint(self.prefix + a).qposadr[0] for a in "xy"])
        self.dof = np.array([model.joint(self.prefix + a).dofadr[0] for a in "xy"])
        self.actuators = np.array([model.actuator(self.prefix + a).id for a in "xy"])
        self.body = model.body(self.prefix + "point").id

    def set_action(self, action: np.ndarray) -> None:
        _drive(self.data, self.qpos, self.actuators, action, self.position_scale)

    def place(self, target: np.ndarray) -> None:
        # A point is teleported: nothing else is moving during the reset, so there is nothing to settle.
        self.data.qpos[self.qpos] = target[:2]
        self.data.qvel[self.dof] = 0.0
        self.data.ctrl[self.actuators] = target[:2]

    def end_effector_position(self) -> np.ndarray:
        return self.data.xpos[self.body].copy()

    def state(self) -> np.ndarray:
        return _states(self.data, self.qpos, self.dof, self.control_dt)

    @classmethod
    def group(cls, robots: Sequence[Robot]) -> RobotGroup:
        return PointGroup(robots)


# One formula for one point (index arrays (2,)) and for a group (index arrays (N, 2)); ``data`` is an MjData or
# its DataViews.
def _drive(data: MjArrays, qpos: np.ndarray, actuators: np.ndarray, action: np.ndarray, scale: float) -> None:
    data.ctrl[actuators] = data.qpos[qpos] + action * scale


def _states(data: MjArrays, qpos: np.ndarray, dof: np.ndarray, control_dt: float) -> np.ndarray:
    return np.concatenate([data.qpos[qpos], data.qvel[dof] * control_dt], axis=-1)


class PointGroup(RobotGroup):
    """Mass points driven and read with one array operation for all of them (the mass-point tasks' steps are short
    enough that a Python loop over the robots is a visible share of them)."""

    def __init__(self, robots: Sequence[PointMass]) -> None:
        super().__init__(robots)
        first = robots[0]
        if len({(robot.control_dt, robot.position_scale) for robot in robots}) != 1:
            raise ValueError("the mass points of one group must share control_dt and position_scale")
        self.views, self.control_dt, self.position_scale = DataViews(first.data), first.control_dt, first.position_scale
        self.qpos = np.array([robot.qpos for robot in robots])
        self.dof = np.array([robot.dof for robot in robots])
        self.actuators = np.array([robot.actuators for robot in robots])
        # The joint action is flat, robot after robot: flat indices drive every point without reshaping it.
        self.qpos_flat, self.actuators_flat = self.qpos.ravel(), self.actuators.ravel()
        self.effectors = flat_index([robot.body for robot in robots], range(3), 3)

    def set_actions(self, action: np.ndarray) -> None:
        _drive(self.views, self.qpos_flat, self.actuators_flat, action, self.position_scale)

    def states(self) -> np.ndarray:
        return _states(self.views, self.qpos, self.dof, self.control_dt)

    def end_effector_positions(self) -> np.ndarray:
        return self.views.xpos_flat[self.effectors]
