"""Interaction regions: the manipulable entities ``s_{N+1} .. s_{N+M}`` of the paper (section 4.1)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import mujoco
import numpy as np


class Region(ABC):
    """A part of the scene that robots manipulate and that has a goal.

    :param name: body name in the compiled model
    :param rgba: colour of the object and (transparent) of its goal marker
    """

    #: width of ``position()`` (and of the region's goal)
    goal_dim: int
    #: width of ``state()``
    state_dim: int

    def __init__(self, name: str, rgba: tuple[float, float, float, float]) -> None:
        self.name, self.rgba = name, rgba

    @abstractmethod
    def attach(self, spec: mujoco.MjSpec) -> None:
        """Add the region's body to the scene spec."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        self.model, self.data, self.control_dt = model, data, control_dt
        self.body = model.body(self.name).id
        self.geom_ids = np.flatnonzero(model.geom_bodyid == self.body)

    @abstractmethod
    def position(self) -> np.ndarray:
        """The achieved goal of this region, shape ``(goal_dim,)``."""

    @abstractmethod
    def state(self) -> np.ndarray:
        """The rest of the region's entity state, shape ``(state_dim,)``."""

    @abstractmethod
    def set_position(self, position: np.ndarray) -> None:
        """Place the region at rest at ``position`` (reset only)."""


class FreeBlock(Region):
    """A cube on a free joint (Fetch's ``object0``: 5 cm, 2 kg).

    State (10 values): orientation quaternion with ``w >= 0`` (4), linear velocity x dt (3), angular velocity x dt (3).
    """

    goal_dim = 3
    state_dim = 10

    def __init__(self, name: str, rgba: tuple[float, float, float, float], half_size: float = 0.025) -> None:
        super().__init__(name, rgba)
        self.half_size = half_size

    def attach(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=self.name, pos=[0, 0, self.half_size])
        body.add_freejoint(name=self.name).damping = 0.01  # Fetch's object joint damping
        body.add_geom(
            name=self.name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[self.half_size] * 3, mass=2.0, rgba=list(self.rgba),
            condim=3,
        )  # fmt: skip

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        super().bind(model, data, control_dt)
        joint = model.joint(self.name)
        self.qpos_adr, self.dof_adr = joint.qposadr[0], joint.dofadr[0]

    def position(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr : self.qpos_adr + 3].copy()

    def state(self) -> np.ndarray:
        quat = self.data.qpos[self.qpos_adr + 3 : self.qpos_adr + 7]
        quat = -quat if quat[0] < 0 else quat  # q and -q are the same rotation
        return np.concatenate([quat, self.data.qvel[self.dof_adr : self.dof_adr + 6] * self.control_dt])

    def set_position(self, position: np.ndarray) -> None:
        self.data.qpos[self.qpos_adr : self.qpos_adr + 7] = [*position, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[self.dof_adr : self.dof_adr + 6] = 0.0


class PlanarDisc(Region):
    """A puck sliding on the table plane on two damped slide joints (the mass-point tasks).

    Modelled as a sphere so that every contact is an analytic sphere-sphere or sphere-box test; seen from above it is a
    disc. State (2 values): velocity x dt.
    """

    goal_dim = 2
    state_dim = 2
    # Viscous drag standing in for table friction: time constant mass / damping = 25 ms, so a disc pushed at full
    # speed (1.25 m/s) coasts about 3 cm once contact is lost.
    damping = 20.0

    def __init__(self, name: str, rgba: tuple[float, float, float, float], radius: float, height: float) -> None:
        super().__init__(name, rgba)
        self.radius, self.height = radius, height

    def attach(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=self.name, pos=[0, 0, self.height])
        for axis_name, axis in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
            body.add_joint(
                name=f"{self.name}/{axis_name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, damping=self.damping
            )
        body.add_geom(
            name=self.name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.radius, 0, 0], mass=0.5, rgba=list(self.rgba)
        )

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        super().bind(model, data, control_dt)
        self.qpos_adr = np.array([model.joint(f"{self.name}/{a}").qposadr[0] for a in "xy"])
        self.dof_adr = np.array([model.joint(f"{self.name}/{a}").dofadr[0] for a in "xy"])

    def position(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr].copy()

    def state(self) -> np.ndarray:
        return self.data.qvel[self.dof_adr] * self.control_dt

    def set_position(self, position: np.ndarray) -> None:
        self.data.qpos[self.qpos_adr] = position
        self.data.qvel[self.dof_adr] = 0.0
