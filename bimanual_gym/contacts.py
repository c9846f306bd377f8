"""Reading the MuJoCo contact list into the signals of the paper's domination and conflict metrics."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import mujoco
import numpy as np

from bimanual_gym.regions import Region
from bimanual_gym.robots.base import Robot


class ContactMonitor:
    """Classifies the active contacts of a step with lookup tables over geom pairs, built once per model.

    Contacts are read after the last physics substep of an env step. A contact counts from MuJoCo's contact list,
    i.e. once the geoms are within their contact margin (1 mm for Fetch).

    :param model: the compiled scene
    :param robots: the robots, in action order
    :param regions: the interaction regions, in goal order
    """

    def __init__(self, model: mujoco.MjModel, robots: Sequence[Robot], regions: Sequence[Region]) -> None:
        self.n_robots, self.n_regions = len(robots), len(regions)
        n_geoms = model.ngeom
        # Per ordered geom pair: the flat (robot, region) cell of gripper_region_contact it sets, or -1.
        self.touch_cell = np.full((n_geoms, n_geoms), -1, dtype=np.intp)
        for i, robot in enumerate(robots):
            for m, region in enumerate(regions):
                grippers, objects = np.ix_(robot.gripper_geom_ids, region.geom_ids)
                self.touch_cell[grippers, objects] = self.touch_cell[objects.T, grippers.T] = i * self.n_regions + m
        # Per ordered geom pair: the flat (i, j) cell of the robot pair matrix, or -1; and whether both are grippers.
        self.robot_cell = np.full((n_geoms, n_geoms), -1, dtype=np.intp)
        self.gripper_pair = np.zeros((n_geoms, n_geoms), dtype=bool)
        for i, j in combinations(range(self.n_robots), 2):
            a, b = np.ix_(robots[i].geom_ids, robots[j].geom_ids)
            self.robot_cell[a, b], self.robot_cell[b.T, a.T] = i * self.n_robots + j, j * self.n_robots + i
            a, b = np.ix_(robots[i].gripper_geom_ids, robots[j].gripper_geom_ids)
            self.gripper_pair[a, b] = self.gripper_pair[b.T, a.T] = True

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, bool, bool, np.ndarray]:
        """Return ``(gripper_region_contact (N, M) bool, interacting (N,) bool, grippers_in_contact,
        robots_in_contact, robot_contact (N, N) bool)``; ``robot_contact`` is symmetric with a false diagonal."""
        n, m = self.n_robots, self.n_regions
        if data.ncon == 0:  # most steps of the mass-point tasks
            return np.zeros((n, m), dtype=bool), np.zeros(n, dtype=bool), False, False, np.zeros((n, n), dtype=bool)
        geoms = data.contact.geom[: data.ncon]
        first, second = geoms[:, 0], geoms[:, 1]
        touching = np.zeros(n * m, dtype=bool)
        cells = self.touch_cell[first, second]
        touching[cells[cells >= 0]] = True
        touching = touching.reshape(n, m)
        robot_contact = np.zeros(n * n, dtype=bool)
        cells = self.robot_cell[first, second]
        between_robots = cells >= 0
        robot_contact[cells[between_robots]] = True
        robot_contact = robot_contact.reshape(n, n)
        robot_contact |= robot_contact.T
        grippers = bool(self.gripper_pair[first, second].any())
        return touching, touching.any(axis=1), grippers, bool(between_robots.any()), robot_contact
