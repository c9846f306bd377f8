"""What every robot of the suite provides to the scene, the env and the metrics."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from itertools import pairwise

import mujoco
import numpy as np


class Robot(ABC):
    """One controllable agent: its part of the MuJoCo model, its action slice and its entity state.

    Subclasses add their bodies to a :class:`mujoco.MjSpec` in ``attach`` and cache every id they need in
    ``bind`` (called once after compilation), so the per-step methods do no name lookups.

    :param name: prefix of every element of this robot in the compiled model (``"robot0"``, ``"robot1"``, ...)
    """

    #: width of this robot's slice of the joint action
    action_dim: int
    #: width of this robot's entity state (a row of the ``robots`` observation)
    state_dim: int

    def __init__(self, name: str) -> None:
        self.name = name
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None

    @property
    def prefix(self) -> str:
        return f"{self.name}/"

    @abstractmethod
    def attach(self, spec: mujoco.MjSpec) -> None:
        """Add this robot to the scene spec."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Cache ids after the scene is compiled."""
        self.model, self.data = model, data
        self.geom_ids = np.array(
            [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name.startswith(self.prefix)]
        )
        self.gripper_geom_ids = np.array(
            [g for g in self.geom_ids if model.body(model.geom_bodyid[g]).name in self.gripper_body_names()]
        )

    @abstractmethod
    def gripper_body_names(self) -> tuple[str, ...]:
        """Full names of the bodies whose contacts with an object count as this robot manipulating it."""

    @abstractmethod
    def set_action(self, action: np.ndarray) -> None:
        """Apply this robot's (already validated and clipped) action slice before the physics substeps."""

    #: whether :meth:`limit_contact_push` must run before every physics substep (a drive that can push with
    #: practically unbounded force into what it touches)
    limits_contact_push = False

    def limit_contact_push(self) -> None:
        """Bound how hard this robot's drive pushes into its current contacts, before the next physics substep.

        Called only when :attr:`limits_contact_push` is set, so only the robots that set it implement it."""
        raise NotImplementedError(f"{type(self).__name__} sets limits_contact_push but has no limit_contact_push")

    @abstractmethod
    def state(self) -> np.ndarray:
        """This robot's entity state, shape ``(state_dim,)``."""

    @abstractmethod
    def end_effector_position(self) -> np.ndarray:
        """World position of the end effector (gripper centre or mass point), shape ``(3,)``."""

    @abstractmethod
    def place(self, target: np.ndarray) -> None:
        """Start moving the end effector to ``target`` during the reset settling phase (see the scene)."""

    @classmethod
    def group(cls, robots: Sequence[Robot]) -> RobotGroup:
        """The robots of a scene (all of this class, bound) as one :class:`RobotGroup`; subclasses whose per-step work
        is a few array gathers return a vectorised group."""
        return RobotGroup(robots)


class RobotGroup:
    """All robots of a scene, driven and read with one call per env step each.

    This base loops over the robots. A vectorised subclass must compute exactly what the loop does (the same
    floating-point operations on the same values), only for all robots at once.

    :param robots: the bound robots, in action order
    """

    def __init__(self, robots: Sequence[Robot]) -> None:
        self.robots = list(robots)
        bounds = np.cumsum([0] + [robot.action_dim for robot in self.robots]).tolist()
        self.action_slices = [slice(start, stop) for start, stop in pairwise(bounds)]
        self.action_dim = bounds[-1]
        self._push_limited = [robot for robot in self.robots if robot.limits_contact_push]

    @staticmethod
    def of(robots: Sequence[Robot]) -> RobotGroup:
        """The fastest group for ``robots``: their class's own when they all share one, else the loop."""
        classes = {type(robot) for robot in robots}
        return classes.pop().group(robots) if len(classes) == 1 else RobotGroup(robots)

    def set_actions(self, action: np.ndarray) -> None:
        """Apply the joint action (validated and clipped), each robot its slice."""
        for robot, part in zip(self.robots, self.action_slices, strict=True):
            robot.set_action(action[part])

    def simulate(self, n_substeps: int) -> None:
        """Advance the physics by one env step of ``n_substeps`` substeps, after :meth:`set_actions`."""
        model, data = self.robots[0].model, self.robots[0].data
        if not self._push_limited:
            mujoco.mj_step(model, data, nstep=n_substeps)
            return
        for _ in range(n_substeps):
            for robot in self._push_limited:
                robot.limit_contact_push()
            mujoco.mj_step(model, data)

    def states(self) -> np.ndarray:
        """Entity states ``(N, state_dim)``."""
        return np.array([robot.state() for robot in self.robots])

    def end_effector_positions(self) -> np.ndarray:
        """End-effector world positions ``(N, 3)``."""
        return np.array([robot.end_effector_position() for robot in self.robots])
