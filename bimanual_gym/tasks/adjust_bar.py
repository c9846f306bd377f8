"""Adjust Bar: lift and turn a heavy bar so that its two ends reach two goals (paper appendix A, Figure 1 (e))."""

from __future__ import annotations

import mujoco
import numpy as np

from bimanual_gym.checks import check_real
from bimanual_gym.regions import BOX, Region
from bimanual_gym.scenes.fetch_table import FetchTableScene
from bimanual_gym.tasks.base import Task

BAR_RGBA = (0.2, 0.45, 0.95, 1.0)


class BarEnd(Region):
    """One end face of the bar: the reference point is the centre of that face, the contact geom the end cap.

    Not placeable: both ends ride on one bar body, which :class:`AdjustBar` poses as a whole.
    """

    placeable = False

    def __init__(self, name: str, rgba, cap_geom: str) -> None:
        super().__init__(name, rgba)
        self.cap_geom = cap_geom

    def attach(self, spec: mujoco.MjSpec) -> None:
        """Nothing to add: :class:`AdjustBar` builds the bar body with both end sites."""

    def contact_geom_names(self) -> list[str]:
        return [self.cap_geom]


class AdjustBar(Task):
    """A ``length`` long, ``mass`` kg bar lies across the table centre along ``x``; the grippers are locked closed, so
    the robots can only lift it by pinching it between them from both ends. Goals: one for each end face, the centre
    ``uniform(goal_height_range)`` above the resting height within ``goal_radius`` of the table centre, the axis turned
    by a yaw in ``+-max_yaw`` and a pitch in ``+-max_pitch``: the goals are exactly ``length`` apart.

    :param scene: a :class:`FetchTableScene` (built with ``gripper_lock="closed"``)
    :param mass: bar mass, kg: heavy enough that friction from one gripper cannot carry it
    :param length: bar length, m: more than its two 6 cm end caps, at most the table length
    """

    default_max_episode_steps = 100
    # 6 cm thick: pinched at the end faces' centres, the closed fingertips stay clear of the table
    half_width = 0.03
    cap_half_length = 0.03
    goal_height_range = (0.05, 0.15)
    goal_radius = 0.05
    max_yaw = np.pi / 6
    max_pitch = np.pi / 12
    start_radius = 0.03
    start_max_yaw = np.pi / 12

    def __init__(self, scene: FetchTableScene, mass: float = 8.0, length: float = 0.4) -> None:
        super().__init__(scene)
        self.mass = check_real("mass", mass, low=0.0, low_open=True, unit="kg")
        # Longer than its two end caps, and lying on the table along x (its ends must stay over the table top).
        table_length = float(scene.table_size[0])
        self.length = check_real("length", length, low=4 * self.cap_half_length, high=table_length, low_open=True,
                                 unit=f"m (the table is {table_length:g} m long)")  # fmt: skip

    #: MuJoCo's friction-to-normal impedance ratio for this scene: with the default 1 a pinched bar creeps down the
    #: soft friction constraints whatever the pinch force; 10 holds it (MuJoCo's advice for grasping)
    impratio = 10.0

    def build(self) -> None:
        self.scene.spec.option.impratio = self.impratio
        body = self.scene.spec.worldbody.add_body(name="bar", pos=[0, 0, self.scene.table_top + self.half_width])
        body.add_freejoint(name="bar").damping = 0.01
        half, cap, w = self.length / 2, self.cap_half_length, self.half_width
        density_mass = self.mass / 3  # caps and middle share the mass; the inertia is that of a uniform bar anyway
        body.add_geom(name="bar/middle", type=BOX, size=[half - 2 * cap, w, w], mass=density_mass, rgba=list(BAR_RGBA))
        for index, sign in enumerate((-1.0, 1.0)):
            cap_name = f"bar/cap{index}"
            body.add_geom(name=cap_name, type=BOX, pos=[sign * (half - cap), 0, 0], size=[cap, w, w],
                          mass=density_mass, rgba=[0.1, 0.25, 0.6, 1])  # fmt: skip
            body.add_site(name=f"bar/end{index}", pos=[sign * half, 0, 0])
            end = BarEnd(f"bar/end{index}", (0.2, 0.45, 0.95, 1.0), cap_name)
            self.scene.add_region(end)

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        joint = model.joint("bar")
        self.qpos_adr, self.dof_adr = joint.qposadr[0], joint.dofadr[0]

    @staticmethod
    def _quat(yaw: float, pitch: float) -> np.ndarray:
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, [0.0, pitch, yaw], "xyz")
        return quat

    def _ends(self, centre: np.ndarray, quat: np.ndarray) -> np.ndarray:
        axis = np.zeros(3)
        mujoco.mju_rotVecQuat(axis, np.array([self.length / 2, 0.0, 0.0]), quat)
        return np.array([centre - axis, centre + axis])

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        rest = self.scene.table_top + self.half_width
        start_xy = rng.uniform(-1, 1, 2) * self.start_radius / np.sqrt(2)
        self._start_pose = (np.array([*start_xy, rest]), self._quat(rng.uniform(-1, 1) * self.start_max_yaw, 0.0))
        radius, angle = self.goal_radius * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        centre = np.array([radius * np.cos(angle), radius * np.sin(angle), rest + rng.uniform(*self.goal_height_range)])
        quat = self._quat(rng.uniform(-1, 1) * self.max_yaw, rng.uniform(-1, 1) * self.max_pitch)
        return self._ends(*self._start_pose), self._ends(centre, quat)

    def place(self, starts: np.ndarray) -> None:
        """Pose the bar at the start :meth:`sample` drew (its end positions ``starts`` follow from that pose)."""
        del starts
        centre, quat = self._start_pose
        data = self.scene.data
        data.qpos[self.qpos_adr : self.qpos_adr + 7] = [*centre, *quat]
        data.qvel[self.dof_adr : self.dof_adr + 6] = 0.0
