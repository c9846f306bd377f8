"""Two mass points on a walled plane: the cheap 2-D twin of the Fetch table."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from bimanual_gym.regions import PlanarDisc, Region
from bimanual_gym.robots.base import Robot
from bimanual_gym.robots.point import PointMass
from bimanual_gym.scenes.base import SceneCapabilities, TableScene

BOX = mujoco.mjtGeom.mjGEOM_BOX


class PointTableScene(TableScene):
    """Mass points and discs moving in the plane of the table top, which is walled so nothing leaves it.

    Same table size and object sampling as :class:`FetchTableScene` (smaller gripper start squares); the plane has no
    contact with the bodies (they move on slide joints), which keeps each step to a handful of analytic sphere
    contacts. 5 ms physics step, 8 substeps: the same 40 ms control period as the Fetch scene.

    With ``n_robots`` 3 or 4, robot 2 stands at the ``-x`` end of the table and robot 3 at the ``+x`` end. Their start
    squares are centred on the ``x`` axis against the end walls, ``gripper_init_size`` wide or narrower: each stays
    two point radii clear of the long-side squares, so no two points can start overlapping (defaults: 27.5 cm squares
    centred 33.75 cm from the centre).

    :param kwargs: table and reset-sampling geometry and ``n_robots`` (2 to 4), see :class:`TableScene` (but no
        ``gripper_init_height``: the points move in the plane); the start squares default to 30 cm centred 17.5 cm
        from the centre line and must lie inside the walls
    """

    timestep = 0.005
    n_substeps = 8
    table_top = 0.0
    point_radius = 0.025
    disc_radius = 0.03
    min_object_separation = 0.07
    wall_thickness = 0.02
    max_robots = 4
    robot_rgba = ((0.1, 0.1, 0.1, 1.0), (0.6, 0.6, 0.6, 1.0), (0.35, 0.2, 0.1, 1.0), (0.1, 0.25, 0.35, 1.0))
    # Points are teleported on reset (see PointMass.place): nothing needs settling.
    home_settle_steps = 0
    reset_settle_steps = 0
    camera_config: dict = {"lookat": np.array([0.0, 0.0, 0.0]), "distance": 1.6, "azimuth": 0.0, "elevation": -70.0}

    def __init__(self, **kwargs: Any) -> None:
        if "gripper_init_height" in kwargs:  # refused rather than ignored
            raise TypeError("gripper_init_height does not apply to the mass-point scene: the points move in the plane")
        # Smaller start squares than the Fetch scene's 40 cm: a point cannot start in the air beyond the table edge,
        # and a start inside a wall would push it out of the walled plane. 30 cm squares centred 17.5 cm from the
        # centre line reach from 2.5 cm off the centre line to the walls' inner faces minus the point radius.
        super().__init__(**{"gripper_init_size": 0.3, "gripper_init_offset": 0.175, **kwargs})
        half_x, half_y = self.table_size / 2 - self.point_radius
        half_size, tol = self.gripper_init_size / 2, 1e-9
        near_edge, far_edge = self.gripper_init_offset - half_size, self.gripper_init_offset + half_size
        if far_edge > half_y + tol or half_size > half_x + tol or near_edge < self.point_radius - tol:
            raise ValueError(
                f"the gripper start squares (gripper_init_offset={self.gripper_init_offset}, gripper_init_size="
                f"{self.gripper_init_size}) must lie inside the walls and apart: need gripper_init_offset + "
                f"gripper_init_size / 2 <= {half_y:.3f} m, gripper_init_size / 2 <= {half_x:.3f} m (half the table "
                f"minus the point radius) and gripper_init_offset - gripper_init_size / 2 >= {self.point_radius} m"
            )
        if self.n_robots > 2 and self._end_square()[1] <= 0:
            raise ValueError(
                f"the table ({self.table_size[0]} m long) leaves no room for start squares at its ends beside the "
                f"{self.gripper_init_size} m squares of robots 0 and 1: lower gripper_init_size or n_robots"
            )

    @property
    def capabilities(self) -> SceneCapabilities:
        return SceneCapabilities(planar=True, pusher_radius=self.point_radius, object_half_size=self.disc_radius)

    def make_robots(self) -> list[Robot]:
        return [
            PointMass(f"robot{i}", self.disc_radius, self.point_radius, self.control_dt, self.robot_rgba[i])
            for i in range(self.n_robots)
        ]

    def _end_square(self) -> tuple[float, float]:
        """Centre distance from the table centre along x and side of the start squares of robots 2 and 3."""
        wall = self.table_size[0] / 2 - self.point_radius
        near = self.gripper_init_size / 2 + 2 * self.point_radius  # clear of the long-side squares
        size = min(self.gripper_init_size, wall - near)
        return wall - size / 2, size

    def gripper_start_centre(self, index: int) -> np.ndarray:
        if index < 2:
            return super().gripper_start_centre(index)[:2]
        distance, _ = self._end_square()
        return np.array([-distance if index == 2 else distance, 0.0])

    def gripper_start_size(self, index: int) -> float:
        return self.gripper_init_size if index < 2 else self._end_square()[1]

    def _add_table(self) -> None:
        world = self.spec.worldbody
        half_x, half_y = self.table_size / 2
        world.add_geom(
            name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[half_x, half_y, 1], rgba=[0.93, 0.93, 0.93, 1],
            contype=0, conaffinity=0,
        )  # fmt: skip
        t, h = self.wall_thickness, 2 * self.disc_radius
        for name, pos, size in (
            ("wall/-x", [-half_x - t, 0, h], [t, half_y + 2 * t, h]),
            ("wall/+x", [half_x + t, 0, h], [t, half_y + 2 * t, h]),
            ("wall/-y", [0, -half_y - t, h], [half_x, t, h]),
            ("wall/+y", [0, half_y + t, h], [half_x, t, h]),
        ):
            world.add_geom(name=name, type=BOX, pos=pos, size=size, rgba=[0.5, 0.5, 0.5, 1])

    def make_object(self, name: str, rgba: tuple[float, float, float, float]) -> Region:
        return PlanarDisc(name, rgba, radius=self.disc_radius, height=self.disc_radius)

    def _goal_marker_size(self) -> tuple[int, list[float]]:
        return mujoco.mjtGeom.mjGEOM_CYLINDER, [self.disc_radius, 0.002, 0]

    def robots_in_object_plane(self) -> list[np.ndarray]:
        # An object sampled over a point would start 3 cm deep in it and be shot away on the first step.
        return [robot.state()[:2] for robot in self.robots]  # qpos: xpos is stale until the reset's mj_forward

    def on_table(self, xy: np.ndarray) -> np.ndarray:
        return xy

    def goal_to_world(self, goal: np.ndarray) -> np.ndarray:
        return np.array([goal[0], goal[1], 0.002])
