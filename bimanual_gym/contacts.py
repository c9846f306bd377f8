"""Reading the MuJoCo contact list into the signals of the paper's domination and conflict metrics."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from bimanual_gym.regions import Region
from bimanual_gym.robots.base import Robot


class ContactMonitor:
    """Classifies the active contacts of a step with lookup tables built once per model.

    Contacts are read after the last physics substep of an env step. A contact counts from MuJoCo's contact list,
    i.e. once the geoms are within their contact margin (1 mm for Fetch).

    :param model: the compiled scene
    :param robots: the robots, in action order
    :param regions: the interaction regions, in goal order
    """

    def __init__(self, model: mujoco.MjModel, robots: Sequence[Robot], regions: Sequence[Region]) -> None:
        self.n_robots, self.n_regions = len(robots), len(regions)
        self.geom_robot = np.full(model.ngeom, -1)
        self.geom_is_gripper = np.zeros(model.ngeom, dtype=bool)
        self.geom_region = np.full(model.ngeom, -1)
        for index, robot in enumerate(robots):
            self.geom_robot[robot.geom_ids] = index
            self.geom_is_gripper[robot.gripper_geom_ids] = True
        for index, region in enumerate(regions):
            self.geom_region[region.geom_ids] = index

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, bool, bool]:
        """Return ``(gripper_region_contact (N, M) bool, grippers_in_contact, robots_in_contact)``."""
        geoms = data.contact.geom[: data.ncon]
        robot, region, gripper = self.geom_robot[geoms], self.geom_region[geoms], self.geom_is_gripper[geoms]
        touching = np.zeros((self.n_robots, self.n_regions), dtype=bool)
        for a, b in ((0, 1), (1, 0)):
            hit = gripper[:, a] & (region[:, b] >= 0)
            touching[robot[hit, a], region[hit, b]] = True
        between_robots = (robot[:, 0] >= 0) & (robot[:, 1] >= 0) & (robot[:, 0] != robot[:, 1])
        grippers = between_robots & gripper[:, 0] & gripper[:, 1]
        return touching, bool(grippers.any()), bool(between_robots.any())
