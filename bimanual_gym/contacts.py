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
        n, m, n_geoms = self.n_robots, self.n_regions, model.ngeom
        self.n_geoms = n_geoms
        # Per ordered geom pair: the flat (robot, region) cell of gripper_region_contact it sets. Pairs that set nothing
        # point at a spare last cell, so a step marks every contact without first filtering the pairs.
        self.touch_cell = np.full((n_geoms, n_geoms), n * m, dtype=np.intp)
        for i, robot in enumerate(robots):
            for k, region in enumerate(regions):
                grippers, objects = np.ix_(robot.gripper_geom_ids, region.geom_ids)
                self.touch_cell[grippers, objects] = self.touch_cell[objects.T, grippers.T] = i * m + k
        # Per ordered geom pair of two robots' links: the flat cells (i, j) and (j, i) of robot_contact (else the spare
        # cell), and whether both geoms are grippers.
        self.robot_cells = np.full((2, n_geoms, n_geoms), n * n, dtype=np.intp)
        self.gripper_pair = np.zeros((n_geoms, n_geoms), dtype=bool)
        for i, j in combinations(range(n), 2):
            a, b = np.ix_(robots[i].geom_ids, robots[j].geom_ids)
            self.robot_cells[0][a, b] = self.robot_cells[1][b.T, a.T] = i * n + j
            self.robot_cells[1][a, b] = self.robot_cells[0][b.T, a.T] = j * n + i
            a, b = np.ix_(robots[i].gripper_geom_ids, robots[j].gripper_geom_ids)
            self.gripper_pair[a, b] = self.gripper_pair[b.T, a.T] = True

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, bool, bool, np.ndarray]:
        """Return ``(gripper_region_contact (N, M) bool, interacting (N,) bool, grippers_in_contact,
        robots_in_contact, robot_contact (N, N) bool)``; ``robot_contact`` is symmetric with a false diagonal."""
        n, m = self.n_robots, self.n_regions
        if data.ncon == 0:  # most steps of the mass-point tasks
            return np.zeros((n, m), dtype=bool), np.zeros(n, dtype=bool), False, False, np.zeros((n, n), dtype=bool)
        geoms = data.contact.geom[: data.ncon]
        # One flat, contiguous pair index: indexing the tables with the strided int32 columns costs several times more.
        pairs = geoms[:, 0] * self.n_geoms + geoms[:, 1]
        touching = np.zeros(n * m + 1, dtype=bool)
        touching[self.touch_cell.ravel()[pairs]] = True
        touching = touching[:-1].reshape(n, m)
        robot_contact = np.zeros(n * n + 1, dtype=bool)
        robot_contact[self.robot_cells.reshape(2, -1)[:, pairs]] = True
        robot_contact = robot_contact[:-1].reshape(n, n)
        grippers = bool(self.gripper_pair.ravel()[pairs].any())
        return touching, touching.any(axis=1), grippers, bool(robot_contact.any()), robot_contact
