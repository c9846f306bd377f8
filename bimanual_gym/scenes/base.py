"""The table shared by every task: geometry, the robots on its two long sides, reset sampling and compilation."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from bimanual_gym.checks import check_real
from bimanual_gym.collision import boxes_as_meshes
from bimanual_gym.regions import FreeBlock, Region, stiffen_block_block_contacts
from bimanual_gym.robots.base import Robot

# Distinct colours for objects and their goal markers, in region order (cycled beyond ten).
PALETTE = (
    (0.90, 0.20, 0.20),
    (0.20, 0.45, 0.95),
    (0.15, 0.75, 0.30),
    (0.95, 0.75, 0.10),
    (0.65, 0.30, 0.85),
    (0.10, 0.80, 0.85),
    (0.95, 0.50, 0.10),
    (0.90, 0.40, 0.70),
    (0.50, 0.35, 0.20),
    (0.55, 0.55, 0.55),
)
GOAL_ALPHA = 0.35


def check_table_size(table_size: object) -> np.ndarray:
    """``(length, depth)`` of the table: two finite numbers > 0, m."""
    try:
        length, depth = table_size  # type: ignore[misc]
    except (TypeError, ValueError):
        raise TypeError(f"table_size must be (length, depth) in m, got {table_size!r}") from None
    return np.array([check_real(name, value, low=0.0, low_open=True, unit="m")
                     for name, value in (("table_size[0]", length), ("table_size[1]", depth))])  # fmt: skip


def palette_rgba(index: int, alpha: float = 1.0) -> tuple[float, float, float, float]:
    return (*PALETTE[index % len(PALETTE)], alpha)


@dataclass(frozen=True)
class SceneCapabilities:
    """What a scene offers the tasks and scripted controllers built on it, stated rather than guessed.

    Tasks and controllers branch on these (a door's knob is a post on top for Fetch arms, a tab across the wall for
    mass points) instead of on ``goal_dim`` or on attributes that only one scene has. Obstacles are not a scene
    capability: every scene hosts the fixed geoms a task adds in its ``build`` (e.g. Push with Door's wall through
    ``SliderTask.build_fixed``), and whether the robots meet them in their own plane, rather than reaching over them,
    is what ``planar`` says.

    :param planar: robots and objects move in the table plane (mass points): positions, goals and region states are
        2-D and the robots move among the objects; otherwise 3-D (Fetch arms above the table)
    :param pusher_radius: distance from an end effector's centre to the surface it pushes with, m (a mass point's
        radius; a closed Fetch gripper's fingers)
    :param object_half_size: half the extent of the scene's movable object, m (a disc's radius, a block's half side)
    """

    planar: bool
    pusher_radius: float
    object_half_size: float


class TableScene(ABC):
    """Two robots facing each other across a ``table_size`` table centred at the world origin.

    Robots 0 and 1 stand on the long sides, robot 0 at negative ``y``. On reset each end effector's projection on the
    table is sampled uniformly in a ``gripper_init_size`` square centred ``gripper_init_offset`` from the table centre
    on its robot's side, at the fixed height ``gripper_init_height`` above the table (paper appendix A). Objects and
    goals are sampled in a ``object_radius`` circle around the centre. Scenes that take more robots
    (``max_robots > 2``) place robots 2 and 3 at the short ends (see :class:`PointTableScene`).

    Subclasses choose the robots, the object type and the physics step, and state their :attr:`capabilities`.

    :param table_size: table length (x) and depth (y), m
    :param gripper_init_size: side of each robot's gripper start square, m (at most the table length)
    :param gripper_init_offset: distance from the table centre to the centre of that square along y, m (the centre
        lies on the table: at most half the table depth)
    :param gripper_init_height: gripper start height above the table top, m (at most ``max_gripper_init_height``)
    :param object_radius: radius of the circle in which objects and goals are sampled, m (objects stay on the table)
    :param n_robots: number of robots, 2 to ``max_robots``
    """

    timestep: float
    n_substeps: int
    table_top: float
    #: centre-to-centre distance below which two sampled objects (or goals) would overlap
    min_object_separation: float
    #: highest gripper start above the table that the robots reach
    max_gripper_init_height: float = 0.3
    #: the most robots this scene places around its table
    max_robots: int = 2

    def __init__(
        self,
        table_size: tuple[float, float] = (1.0, 0.7),
        gripper_init_size: float = 0.4,
        gripper_init_offset: float = 0.2,
        gripper_init_height: float = 0.12,
        object_radius: float = 0.2,
        n_robots: int = 2,
    ) -> None:
        integer = isinstance(n_robots, int | np.integer) and not isinstance(n_robots, bool)
        if not integer or not 2 <= n_robots <= self.max_robots:
            more = "" if self.max_robots > 2 else " (the Fetch scenes have two arms; the mass-point ones up to 4)"
            raise ValueError(f"n_robots must be an integer in [2, {self.max_robots}]{more}, got {n_robots!r}")
        self.n_robots = int(n_robots)
        self.table_size = check_table_size(table_size)
        half_length, half_depth = self.table_size / 2
        # On the table: each start square's centre, its width along the table, and the whole object circle.
        check_real("gripper_init_size", gripper_init_size, low=0.0, high=float(self.table_size[0]), unit="m")
        check_real("gripper_init_offset", gripper_init_offset, low=0.0, high=float(half_depth), unit="m")
        check_real("gripper_init_height", gripper_init_height, low=0.0, high=self.max_gripper_init_height, unit="m")
        if gripper_init_offset < gripper_init_size / 2 - 1e-9:  # both robots' grippers would start in one place
            raise ValueError(
                f"the two robots' gripper start squares overlap (gripper_init_offset={gripper_init_offset}, "
                f"gripper_init_size={gripper_init_size}): need gripper_init_offset >= gripper_init_size / 2"
            )
        object_limit = float(min(half_length, half_depth) - self.min_object_separation / 2)
        check_real("object_radius", object_radius, low=0.0, high=round(object_limit, 4), unit="m")
        self.gripper_init_size = gripper_init_size
        self.gripper_init_offset = gripper_init_offset
        self.gripper_init_height = gripper_init_height
        self.object_radius = object_radius
        self.spec = mujoco.MjSpec()
        self.spec.option.timestep = self.timestep
        self.spec.visual.global_.offwidth = 1280
        self.spec.visual.global_.offheight = 960
        self.spec.worldbody.add_light(
            pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.8] * 3
        )
        self.robots: list[Robot] = self.make_robots()
        self._regions: list[Region] = []
        self._goal_markers: list[str] = []
        self._add_table()
        for robot in self.robots:
            robot.attach(self.spec)

    #: fraction of the ideal packing ``((R + d / 2) / (d / 2))^2`` that the rejection sampler of
    #: :meth:`sample_positions` fills every time (measured: 100% success over 40 seeds up to 0.42, none beyond 0.55)
    reliable_packing = 0.4

    @property
    def max_objects(self) -> int:
        """How many objects (and goals) :meth:`sample_positions` reliably places ``min_object_separation`` apart in
        the object circle (14 with the default 20 cm circle and 5 cm blocks)."""
        ratio = (self.object_radius + self.min_object_separation / 2) / (self.min_object_separation / 2)
        return max(1, int(self.reliable_packing * ratio**2))

    @property
    def regions(self) -> tuple[Region, ...]:
        """The regions in the order :meth:`add_region` added them (goal order), read-only.

        The scene owns this list, the only one: adding a region to the model, its goal marker and its binding on
        :meth:`compile` are one step, so the list is complete and in marker order by construction. Tasks read it
        (:attr:`Task.regions <bimanual_gym.tasks.base.Task.regions>` is this tuple) and never keep a copy.
        """
        return tuple(self._regions)

    @property
    def control_dt(self) -> float:
        return self.timestep * self.n_substeps

    @abstractmethod
    def make_robots(self) -> list[Robot]:
        """The robots, robot 0 on the negative-y side."""

    @abstractmethod
    def _add_table(self) -> None:
        """Add the floor, the table and anything fixed around it to ``self.spec``."""

    @abstractmethod
    def make_object(self, name: str, rgba: tuple[float, float, float, float]) -> Region:
        """A movable object of this scene's kind (a block for Fetch, a disc for mass points)."""

    @property
    @abstractmethod
    def capabilities(self) -> SceneCapabilities:
        """What tasks and controllers may rely on in this scene (built from the scene's own dimensions)."""

    @property
    def goal_dim(self) -> int:
        """Size of a region's position and goal: 2 in a planar scene, else 3."""
        return 2 if self.capabilities.planar else 3

    @abstractmethod
    def _goal_marker_size(self) -> tuple[int, list[float]]:
        """Geom type and size of a goal marker."""

    def add_region(self, region: Region) -> Region:
        """Add a region and a transparent goal marker of its colour to the scene before compilation."""
        region.attach(self.spec)
        self._regions.append(region)
        kind, size = self._goal_marker_size()
        # A mocap body per marker: MuJoCo does not recompute world-body sites after model.site_pos changes.
        name = f"goal/{region.name}"
        marker = self.spec.worldbody.add_body(name=name, mocap=True)
        marker.add_site(name=name, type=kind, size=size, rgba=[*region.rgba[:3], GOAL_ALPHA])
        self._goal_markers.append(name)
        return region

    def compile(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """Compile the scene, bind robots and regions, and record the robots' home configuration."""
        stiffen_block_block_contacts(self.spec, [r for r in self._regions if isinstance(r, FreeBlock)])
        boxes_as_meshes(self.spec)
        self.model = self.spec.compile()
        # The spec has done its job, and it would stop the env from pickling or deep-copying (MjSpec does neither).
        self.spec = None
        self.data = mujoco.MjData(self.model)
        for robot in self.robots:
            robot.bind(self.model, self.data)
        for region in self._regions:
            region.bind(self.model, self.data, self.control_dt)
        self.goal_mocap_ids = np.array([self.model.body(name).mocapid[0] for name in self._goal_markers], dtype=int)
        self._home_qpos = self._settle_home()
        return self.model, self.data

    def _settle_home(self) -> np.ndarray:
        """Drive every end effector to the centre of its start square once; resets start from this pose."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        for index, robot in enumerate(self.robots):
            robot.place(self.gripper_start_centre(index))
        mujoco.mj_step(self.model, self.data, nstep=self.home_settle_steps)
        return self.data.qpos.copy()

    home_settle_steps = 1000
    #: physics steps to let end effectors reach their sampled start positions on reset
    reset_settle_steps = 200

    def gripper_start_centre(self, index: int) -> np.ndarray:
        side = -1.0 if index == 0 else 1.0
        return np.array([0.0, side * self.gripper_init_offset, self.table_top + self.gripper_init_height])

    def gripper_start_size(self, index: int) -> float:
        """Side of robot ``index``'s start square."""
        return self.gripper_init_size

    def reset_robots(self, rng: np.random.Generator, accept: Callable[[np.ndarray], bool] | None = None) -> None:
        """Restore the home pose and move each end effector to a fresh sample of its start square (resampled until
        ``accept(position)`` holds, for tasks with fixed obstacles in the square)."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self._home_qpos
        mujoco.mj_forward(self.model, self.data)
        for index, robot in enumerate(self.robots):
            half = self.gripper_start_size(index) / 2
            for _ in range(1000):
                target = self.gripper_start_centre(index)
                target[:2] += rng.uniform(-half, half, size=2)
                if accept is None or accept(target):
                    break
            else:
                raise ValueError(
                    f"no start position in robot {index}'s gripper start square (gripper_init_offset="
                    f"{self.gripper_init_offset}, gripper_init_size={self.gripper_init_size}) is clear of the task's "
                    "fixed obstacles (e.g. a door knob): move or enlarge the square"
                )
            robot.place(target)
        mujoco.mj_step(self.model, self.data, nstep=self.reset_settle_steps)
        self.data.qvel[:] = 0.0
        self.data.time = 0.0

    def sample_positions(
        self,
        rng: np.random.Generator,
        n: int,
        avoid: np.ndarray | None = None,
        accept: Callable[[np.ndarray], bool] | None = None,
        max_tries: int = 10_000,
        clear_of_robots: bool = False,
    ) -> np.ndarray:
        """``n`` points ``(n, 2)`` uniform in the object circle, pairwise and from ``avoid`` at least
        ``min_object_separation`` apart, each satisfying ``accept`` (rejection sampling). With ``clear_of_robots``
        (object starts) they also keep that distance from the robots that move in the object plane."""
        placed = [] if avoid is None else [p[:2] for p in np.atleast_2d(avoid)]
        if clear_of_robots:
            placed += [p[:2] for p in self.robots_in_object_plane()]
        points = []
        for _ in range(max_tries):
            if len(points) == n:
                break
            radius = self.object_radius * np.sqrt(rng.uniform())
            angle = rng.uniform(0, 2 * np.pi)
            candidate = np.array([radius * np.cos(angle), radius * np.sin(angle)])
            if (accept is None or accept(candidate)) and all(
                np.linalg.norm(candidate - p) >= self.min_object_separation for p in placed
            ):
                points.append(candidate)
                placed.append(candidate)
        if len(points) < n:
            raise ValueError(
                f"could not place {n} objects {self.min_object_separation} m apart in a circle of radius "
                f"{self.object_radius} m: lower n_objects or raise object_radius"
            )
        return np.array(points)

    def robots_in_object_plane(self) -> list[np.ndarray]:
        """End-effector positions of the robots that move among the objects (none: Fetch grippers start above)."""
        return []

    @abstractmethod
    def on_table(self, xy: np.ndarray) -> np.ndarray:
        """Positions ``(n, goal_dim)`` of objects resting on the table at the planar points ``xy`` ``(n, 2)``."""

    def show_goals(self, goals: np.ndarray) -> None:
        """Move the goal markers (``goals`` has one row per marked region)."""
        for mocap, goal in zip(self.goal_mocap_ids, goals, strict=True):
            self.data.mocap_pos[mocap] = self.goal_to_world(goal)

    def goal_to_world(self, goal: np.ndarray) -> np.ndarray:
        return goal

    camera_config: dict = {"lookat": np.array([0.0, 0.0, 0.4]), "distance": 2.4, "azimuth": 25.0, "elevation": -35.0}
