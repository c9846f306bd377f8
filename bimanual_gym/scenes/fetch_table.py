"""Two Fetch robots facing each other across the table (the robot tasks of the paper)."""

from __future__ import annotations

import mujoco
import numpy as np

from bimanual_gym.regions import FreeBlock, Region, stiff_contact
from bimanual_gym.robots.base import Robot
from bimanual_gym.robots.fetch import FetchArm
from bimanual_gym.scenes.base import SceneCapabilities, TableScene

BOX = mujoco.mjtGeom.mjGEOM_BOX


class FetchTableScene(TableScene):
    """Fetch robots on both long sides of a 0.4 m high table, with gymnasium-robotics' Fetch control period (40 ms).

    Physics steps are 1 ms (40 substeps), half of Fetch's 2 ms: the mocap weld swings a gripper through a block at
    up to a few m/s, and at 2 ms a struck block spun fast enough for its corners to sink 2 cm into the table for a
    substep. The weld keeps Fetch's softness, so the gripper follows the mocap as in Fetch. Table and floor have hard
    contacts (:func:`~bimanual_gym.regions.stiff_contact`); box geoms collide as meshes
    (:func:`~bimanual_gym.collision.boxes_as_meshes`). Penetration over random steps: ``benchmarks/penetration.py``.

    Each base stands ``base_distance`` m behind the table edge, the distance of Fetch's base from its table in
    gymnasium-robotics, so that both robots reach the whole object circle.

    :param gripper_lock: ``None``, ``"open"`` or ``"closed"`` for both robots (see :class:`FetchArm`)
    :param kwargs: geometry of the table and of the reset sampling, see :class:`TableScene`
    """

    timestep = 0.001
    n_substeps = 40
    # The settling phases of the base scene, counted in 1 ms steps: 2 s to reach the home pose, 0.4 s per reset.
    home_settle_steps = 2000
    reset_settle_steps = 400
    table_top = 0.4
    block_half_size = 0.025
    #: centre-to-surface distance of a closed gripper pushing with its fingers, m (what the scripted pushes assume)
    closed_gripper_radius = 0.02
    # Corner-to-corner diagonal of a 5 cm block (7.1 cm) plus a margin: sampled blocks never touch.
    min_object_separation = 0.08
    base_distance = 0.36

    def __init__(self, gripper_lock: str | None = None, **kwargs) -> None:
        self.gripper_lock = gripper_lock
        super().__init__(**kwargs)

    @property
    def capabilities(self) -> SceneCapabilities:
        return SceneCapabilities(
            planar=False, pusher_radius=self.closed_gripper_radius, object_half_size=self.block_half_size
        )

    def make_robots(self) -> list[Robot]:
        reach = self.table_size[1] / 2 + self.base_distance
        return [
            FetchArm(f"robot{i}", np.array([0.0, side * reach, 0.0]), yaw, self.gripper_lock, self.control_dt)
            for i, (side, yaw) in enumerate(((-1.0, np.pi / 2), (1.0, -np.pi / 2)))
        ]

    def _add_table(self) -> None:
        world = self.spec.worldbody
        world.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.5, 2.5, 1], rgba=[0.2, 0.2, 0.2, 1],
            **stiff_contact(self.timestep),
        )  # fmt: skip
        half = self.table_top / 2
        table = world.add_body(name="table", pos=[0, 0, half])
        table.add_geom(
            name="table", type=BOX, size=[*(self.table_size / 2), half], rgba=[0.93, 0.93, 0.93, 1],
            **stiff_contact(self.timestep),
        )  # fmt: skip

    def make_object(self, name: str, rgba: tuple[float, float, float, float]) -> Region:
        return FreeBlock(name, rgba, half_size=self.block_half_size)

    def _goal_marker_size(self) -> tuple[int, list[float]]:
        return BOX, [self.block_half_size] * 3

    def on_table(self, xy: np.ndarray) -> np.ndarray:
        return np.column_stack([xy, np.full(len(xy), self.resting_height())])

    def resting_height(self) -> float:
        """Height of a block's centre lying on the table."""
        return self.table_top + self.block_half_size
