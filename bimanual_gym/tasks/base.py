"""A task: its interaction regions, where they start, where their goals are, and how long an episode lasts."""

from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property

import mujoco
import numpy as np

from bimanual_gym.checks import check_count
from bimanual_gym.regions import Region, RegionReader
from bimanual_gym.scenes.base import TableScene, palette_rgba
from bimanual_gym.views import DataViews, flat_index


def check_object_room(scene: TableScene, n_points: int, what: str = "n_objects") -> None:
    """Refuse more objects than the scene's object circle holds (before the scene is built: MuJoCo would otherwise
    spend minutes or run out of memory on the overlapping bodies, and reset could never place them)."""
    if n_points > scene.max_objects:
        raise ValueError(
            f"{what} must be at most {scene.max_objects} with object_radius={scene.object_radius} m: more objects do "
            f"not fit {scene.min_object_separation} m apart in the object circle; raise scene_kwargs['object_radius'] "
            "for more"
        )


class Task(ABC):
    """Adds its regions to a scene and samples their start positions and goals on reset.

    On reset every placeable region (a free object) is placed at a sampled start and every other region returns to
    its own start state (a panel closed), see :attr:`Region.placeable <bimanual_gym.regions.Region.placeable>`.

    :param scene: the scene to build in (not yet compiled)
    """

    def __init__(self, scene: TableScene) -> None:
        self.scene = scene
        self.goals = np.zeros((0, scene.goal_dim))

    @property
    def regions(self) -> tuple[Region, ...]:
        """The task's regions in goal order: a read-only view of the scene's list (:attr:`TableScene.regions
        <bimanual_gym.scenes.base.TableScene.regions>`), which :meth:`build` fills with ``scene.add_region``."""
        return self.scene.regions

    @property
    @abstractmethod
    def default_max_episode_steps(self) -> int:
        """Episode length when the env is not given one."""

    @abstractmethod
    def build(self) -> None:
        """Add the regions to ``self.scene`` (before it is compiled)."""

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Start positions as :meth:`place` takes them (by default one row per placeable region) and the goals of all
        ``M`` regions ``(M, goal_dim)``, in region order."""

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Cache ids after the scene is compiled (for state the regions do not own)."""
        del model, data  # most tasks keep all their state in their regions

    def robot_start_ok(self, position: np.ndarray) -> bool:
        """Whether an end effector may start at ``position`` (tasks with fixed obstacles refuse some)."""
        return True

    def reset(self, rng: np.random.Generator) -> None:
        """Sample the starts and goals (the task's only random draws), put the regions at their starts and show the
        goals."""
        starts, self.goals = self.sample(rng)
        self.place(starts)
        self.scene.show_goals(self.goals)

    def place(self, starts: np.ndarray) -> None:
        """Put every region at its start: the placeable ones at their rows of ``starts``, the others in their own
        start state. Tasks whose regions ride on one body they pose themselves override this."""
        placeable = [region for region in self.regions if region.placeable]
        for region, position in zip(placeable, starts, strict=True):
            region.set_position(position)
        for region in self.regions:
            if not region.placeable:
                region.return_to_rest()

    @property
    def required_regions(self) -> np.ndarray:
        """``(M,)`` bool: the regions whose goals define success. Helper regions (a lid or door to hold open) only
        count in the informative reward."""
        return np.ones(len(self.regions), dtype=bool)

    def achieved_goal(self) -> np.ndarray:
        """Every region's position (its site's), in region order, flat ``(M * goal_dim,)``."""
        return self._views.site_xpos_flat[self._goal_index]

    @cached_property
    def _views(self) -> DataViews:
        return DataViews(self.regions[0].data)

    @cached_property
    def _goal_index(self) -> np.ndarray:
        sites = [region.site for region in self.regions]
        return flat_index(sites, range(self.scene.goal_dim), 3).ravel()

    def desired_goal(self) -> np.ndarray:
        return self.goals.ravel()

    def region_states(self) -> np.ndarray:
        """Every region's state ``(M, state_dim)``, in region order."""
        return self._reader.states()

    @cached_property
    def _reader(self) -> RegionReader:
        return RegionReader(self.regions)


class ObjectsTask(Task):
    """A task whose regions are ``n_objects`` movable objects of the scene's kind, one goal each.

    :param scene: the scene to build in
    :param n_objects: number of objects (1..8 in the paper; more are allowed while they fit in the object circle)
    :param steps_per_object: episode length per object when the env is not given ``max_episode_steps`` (paper: 50)
    """

    def __init__(self, scene: TableScene, n_objects: int = 1, steps_per_object: int = 50) -> None:
        super().__init__(scene)
        self.n_objects = check_count("n_objects", n_objects)
        check_object_room(scene, self.n_objects)
        self.steps_per_object = check_count("steps_per_object", steps_per_object)

    @property
    def default_max_episode_steps(self) -> int:
        return self.steps_per_object * self.n_objects

    def build(self) -> None:
        for index in range(self.n_objects):
            self.scene.add_region(self.scene.make_object(f"object{index}", palette_rgba(index)))
