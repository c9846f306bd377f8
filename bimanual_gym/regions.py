"""Interaction regions: the manipulable entities ``s_{N+1} .. s_{N+M}`` of the paper (section 4.1).

A region is a reference point (a MuJoCo site) on a body: its position is the region's achieved goal, and its state is
the body's pose and the point's velocity, the same fields for every kind of region so that the rows of the
``regions`` observation line up. 3-D regions (Fetch scenes): orientation quaternion with ``w >= 0`` (4), linear
velocity x dt (3), angular velocity x dt (3). Planar regions (mass-point scenes): linear velocity x dt (2).

Two kinds of region start an episode differently (:attr:`Region.placeable`): a free object is placed at a position
its task samples (:meth:`Region.set_position`); a sliding panel is held by its joint and returns to its closed state
(:meth:`Region.return_to_rest`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import mujoco
import numpy as np

from bimanual_gym.views import DataViews, flat_index

BOX = mujoco.mjtGeom.mjGEOM_BOX


def stiff_contact(timestep: float) -> dict:
    """Contact parameters for walls and panels that must stop an object pushed by a mocap-driven gripper.

    Fetch's mocap weld pushes with practically unbounded force; with MuJoCo's default soft contacts a block then sinks
    2 cm into a door or wall and squeezes through a closed one, and a block pressed onto the table 5 cm into it. The
    stiff time constant (two physics steps, 4 ms at least) and a sharp impedance keep penetration near 1 mm; ``solmix``
    makes these values win over the other geom's. Used for everything fixed (floor, table, walls) and the panels.
    """
    # 4 ms at least: at 2 ms (two 1 ms steps) a block wedged between a finger and the table chattered
    return {"solref": [max(2 * timestep, 0.004), 1.0], "solimp": [0.99, 0.999, 0.001, 0.5, 2.0], "solmix": 1000.0}


SLIDE = mujoco.mjtJoint.mjJNT_SLIDE

# MuJoCo's default geom friction (sliding, torsional, rolling), as a contact pair's five coefficients.
_DEFAULT_PAIR_FRICTION = [1.0, 1.0, 0.005, 0.0001, 0.0001]


def _translates_only(model: mujoco.MjModel, body: int) -> bool:
    """Whether every joint between ``body`` and the world is a slide joint (the body can translate, never rotate)."""
    while body > 0:
        start, count = model.body_jntadr[body], model.body_jntnum[body]
        if any(model.jnt_type[joint] != SLIDE for joint in range(start, start + count)):
            return False
        body = model.body_parentid[body]
    return True


class Region(ABC):
    """A reference point on a body that robots manipulate and that has a goal.

    :param name: name of the region's site (and, for single-region bodies, of the body)
    :param rgba: colour of the object and (transparent) of its goal marker
    :param planar: 2-D position and state (mass-point scenes)
    """

    #: whether the task places the region at a sampled start position (:meth:`set_position`: a free object); a region
    #: that is not placeable starts from a state of its own instead (:meth:`return_to_rest`: a panel closed) or is
    #: placed by its task with the body that carries it (the bar's ends)
    placeable: ClassVar[bool] = True

    def __init__(self, name: str, rgba: tuple[float, float, float, float], planar: bool = False) -> None:
        self.name, self.rgba, self.planar = name, rgba, planar
        self.goal_dim = 2 if planar else 3
        self.state_dim = 2 if planar else 10

    @abstractmethod
    def attach(self, spec: mujoco.MjSpec) -> None:
        """Add the region's body (with a site named ``self.name``) to the scene spec."""

    @abstractmethod
    def contact_geom_names(self) -> list[str]:
        """Geoms whose contacts with a gripper count as manipulating this region."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        self.model, self.data, self.control_dt = model, data, control_dt
        self.site = model.site(self.name).id
        self.body = model.site_bodyid[self.site]
        self.geom_ids = np.array([model.geom(name).id for name in self.contact_geom_names()], dtype=int)
        #: no joint between the body and the world rotates it (so the body's angular velocity is exactly zero)
        self.translates_only = _translates_only(model, self.body)

    def position(self) -> np.ndarray:
        """The achieved goal of this region, shape ``(goal_dim,)``."""
        return self.data.site_xpos[self.site, : self.goal_dim].copy()

    def state(self) -> np.ndarray:
        """The rest of the region's entity state, shape ``(state_dim,)`` (the env reads all regions at once through a
        :class:`RegionReader`)."""
        return RegionReader([self]).states()[0]

    def set_position(self, position: np.ndarray) -> None:
        """Place a placeable region at rest at ``position`` (reset only)."""
        raise NotImplementedError(f"{type(self).__name__} is not placeable: it is not placed by position")

    def return_to_rest(self) -> None:
        """Put a region that is not placeable back in its own start state (reset only)."""
        raise NotImplementedError(f"{type(self).__name__} has no start state of its own: its task places it")


class RegionReader:
    """Reads the states of bound regions, all at once: the formula of :meth:`Region.state` for every row.

    :param regions: bound regions sharing one kind (all planar or all 3-D) and one control period
    """

    def __init__(self, regions: Sequence[Region]) -> None:
        first = regions[0]
        if len({(region.planar, region.control_dt) for region in regions}) != 1:
            raise ValueError("the regions read together must all be planar or all 3-D, with one control period")
        self.model, self.views = first.model, DataViews(first.data)
        self.planar, self.control_dt = first.planar, first.control_dt
        self.sites = [region.site for region in regions]
        bodies = [region.body for region in regions]
        self.quats = flat_index(bodies, range(4), 4)
        # A body that only translates has an angular velocity of exactly zero, so every point of it moves with the
        # linear part of its cvel: the value mj_objectVelocity returns for the site, read without one call per region.
        self.planar_velocities = (
            flat_index(bodies, range(3, 5), 6) if self.planar and all(r.translates_only for r in regions) else None
        )
        self.velocity = np.zeros((len(regions), 6))

    def states(self) -> np.ndarray:
        """``(M, state_dim)``: planar regions: linear velocity x dt (2); 3-D regions: orientation quaternion with
        ``w >= 0`` (4), linear velocity x dt (3), angular velocity x dt (3)."""
        views, dt, velocity = self.views, self.control_dt, self.velocity
        if self.planar_velocities is not None:
            return views.cvel_flat[self.planar_velocities] * dt
        for row, site in enumerate(self.sites):
            mujoco.mj_objectVelocity(self.model, views.data, mujoco.mjtObj.mjOBJ_SITE, site, velocity[row], 0)
        if self.planar:
            return velocity[:, 3:5] * dt
        quats = views.xquat_flat[self.quats]
        states = np.empty((len(self.sites), 10))
        states[:, :4] = np.where(quats[:, :1] < 0, -quats, quats)  # q and -q are the same rotation
        states[:, 4:7] = velocity[:, 3:] * dt
        states[:, 7:] = velocity[:, :3] * dt
        return states


class FreeBlock(Region):
    """A cube on a free joint (Fetch's ``object0``: 5 cm, 2 kg, joint damping 0.01).

    Its contacts with the fingers keep MuJoCo's default softness, which the scripted grasps and stacks are tuned on:
    harder ones (the Fetch geoms' or :func:`stiff_contact`) pinch so rigidly that a block chatters between two fingers
    and the stacking success drops from 0.9 to 0.6. The table and floor are hard (their ``solmix`` wins), so a block
    pressed or dropped onto them does not sink in, and so are the contacts between two blocks
    (:func:`stiffen_block_block_contacts`).
    """

    def __init__(self, name: str, rgba: tuple[float, float, float, float], half_size: float = 0.025) -> None:
        super().__init__(name, rgba)
        self.half_size = half_size

    def attach(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=self.name, pos=[0, 0, self.half_size])
        body.add_freejoint(name=self.name).damping = 0.01
        body.add_geom(name=self.name, type=BOX, size=[self.half_size] * 3, mass=2.0, rgba=list(self.rgba), condim=3)
        body.add_site(name=self.name)

    def contact_geom_names(self) -> list[str]:
        return [self.name]

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        super().bind(model, data, control_dt)
        joint = model.joint(self.name)
        self.qpos_adr, self.dof_adr = joint.qposadr[0], joint.dofadr[0]

    def set_position(self, position: np.ndarray) -> None:
        self.data.qpos[self.qpos_adr : self.qpos_adr + 7] = [*position, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[self.dof_adr : self.dof_adr + 6] = 0.0


def stiffen_block_block_contacts(spec: mujoco.MjSpec, blocks: Sequence[FreeBlock]) -> None:
    """Give every pair of ``blocks`` the hard contact of :func:`stiff_contact`, as explicit contact pairs (which
    replace MuJoCo's mixing of the two geoms' parameters for that pair only).

    A finger that closes on a block alone flings it at over 1 m/s; at the default softness (20 ms) it then sank 2 cm
    into the block it hit.
    """
    hard = stiff_contact(spec.option.timestep)
    del hard["solmix"]  # a pair's own parameters are used as they are
    for index, first in enumerate(blocks):
        for second in blocks[index + 1 :]:
            spec.add_pair(
                geomname1=first.name, geomname2=second.name, condim=3, friction=_DEFAULT_PAIR_FRICTION, **hard
            )


class PlanarDisc(Region):
    """A puck sliding on the table plane on two damped slide joints (the mass-point tasks).

    Modelled as a sphere so that every contact is an analytic sphere-sphere or sphere-box test; seen from above it is a
    disc.
    """

    # Viscous drag standing in for table friction: time constant mass / damping = 25 ms, so a disc pushed at full
    # speed (1.25 m/s) coasts about 3 cm once contact is lost.
    damping = 20.0

    def __init__(self, name: str, rgba: tuple[float, float, float, float], radius: float, height: float) -> None:
        super().__init__(name, rgba, planar=True)
        self.radius, self.height = radius, height

    def attach(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=self.name, pos=[0, 0, self.height])
        for axis_name, axis in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
            body.add_joint(name=f"{self.name}/{axis_name}", type=SLIDE, axis=axis, damping=self.damping)
        body.add_geom(
            name=self.name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.radius, 0, 0], mass=0.5, rgba=list(self.rgba)
        )
        body.add_site(name=self.name)

    def contact_geom_names(self) -> list[str]:
        return [self.name]

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        super().bind(model, data, control_dt)
        self.qpos_adr = np.array([model.joint(f"{self.name}/{a}").qposadr[0] for a in "xy"])
        self.dof_adr = np.array([model.joint(f"{self.name}/{a}").dofadr[0] for a in "xy"])

    def set_position(self, position: np.ndarray) -> None:
        self.data.qpos[self.qpos_adr] = position
        self.data.qvel[self.dof_adr] = 0.0


class SpringSlider(Region):
    """A sliding panel (a door or a lid) on a spring that pulls it closed, with a knob that robots push.

    The panel slides along ``axis`` on a joint with stiffness ``stiffness`` and reference 0 (closed), so it closes by
    itself when nobody holds it; its range is ``[0, travel]``. The region's point is the knob; its goal is the knob
    position when fully open.

    :param name: region (site and knob geom) name
    :param rgba: colour
    :param closed_position: world position of the panel centre when closed
    :param panel_half_size: half sizes of the panel box
    :param knob_offset: knob centre relative to the panel centre
    :param knob_half_size: half sizes of the knob box
    :param axis: opening direction (unit vector)
    :param travel: opening range, m
    :param stiffness: spring stiffness, N/m
    :param damping: joint damping, N s/m
    :param mass: panel mass, kg
    :param planar: mass-point scene
    """

    #: the joint holds the panel: every episode starts with it closed (:meth:`return_to_rest`)
    placeable = False
    panel_friction = 0.05

    def __init__(
        self,
        name: str,
        rgba: tuple[float, float, float, float],
        closed_position: np.ndarray,
        panel_half_size: np.ndarray,
        knob_offset: np.ndarray,
        knob_half_size: np.ndarray,
        axis: np.ndarray,
        travel: float,
        stiffness: float,
        damping: float,
        mass: float = 0.5,
        planar: bool = False,
    ) -> None:
        super().__init__(name, rgba, planar)
        self.closed_position = np.asarray(closed_position, dtype=float)
        self.panel_half_size, self.knob_offset = np.asarray(panel_half_size), np.asarray(knob_offset)
        self.knob_half_size, self.axis = np.asarray(knob_half_size), np.asarray(axis, dtype=float)
        self.travel, self.stiffness, self.damping, self.mass = travel, stiffness, damping, mass

    def attach(self, spec: mujoco.MjSpec) -> None:
        body = spec.worldbody.add_body(name=f"{self.name}/panel", pos=self.closed_position)
        body.add_joint(
            name=f"{self.name}/slide", type=SLIDE, axis=self.axis, stiffness=self.stiffness, springref=0.0,
            damping=self.damping, range=[0.0, self.travel], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )  # fmt: skip
        # A slick, hard panel: an object pushed against it can neither drag it open by friction nor sink through it.
        body.add_geom(
            name=f"{self.name}/panel", type=BOX, size=self.panel_half_size, mass=self.mass, rgba=list(self.rgba),
            friction=[self.panel_friction, 0.005, 0.0001], **stiff_contact(spec.option.timestep),
        )  # fmt: skip
        body.add_geom(name=self.name, type=BOX, pos=self.knob_offset, size=self.knob_half_size, mass=0.05,
                      rgba=[*(0.6 * np.array(self.rgba[:3])), 1.0], **stiff_contact(spec.option.timestep))  # fmt: skip
        body.add_site(name=self.name, pos=self.knob_offset)

    def contact_geom_names(self) -> list[str]:
        return [f"{self.name}/panel", self.name]

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float) -> None:
        super().bind(model, data, control_dt)
        joint = model.joint(f"{self.name}/slide")
        self.qpos_adr, self.dof_adr = joint.qposadr[0], joint.dofadr[0]

    def opening(self) -> float:
        """How far the panel is open, m."""
        return float(self.data.qpos[self.qpos_adr])

    def open_goal(self) -> np.ndarray:
        """The knob position when fully open."""
        return (self.closed_position + self.knob_offset + self.axis * self.travel)[: self.goal_dim]

    def return_to_rest(self) -> None:
        """Close the panel, at rest."""
        self.data.qpos[self.qpos_adr] = 0.0
        self.data.qvel[self.dof_adr] = 0.0
