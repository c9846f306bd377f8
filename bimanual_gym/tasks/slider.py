"""Tasks with one object and one spring-loaded panel (a door or a lid) that must be held open meanwhile."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from bimanual_gym.checks import check_real
from bimanual_gym.regions import Region, SpringSlider
from bimanual_gym.scenes.base import TableScene, palette_rgba
from bimanual_gym.tasks.base import Task


class SliderTask(Task):
    """Regions: the object (required: its goal defines success) and the panel's knob (a helper region whose goal is
    "fully open"; it counts only in the informative reward, as in the paper).

    :param scene: the scene to build in
    :param stiffness: spring stiffness of the panel joint, N/m
    :param damping: panel joint damping, N s/m
    """

    default_max_episode_steps = 100
    travel = 0.16

    def __init__(self, scene: TableScene, stiffness: float = 200.0, damping: float = 10.0) -> None:
        super().__init__(scene)
        self.stiffness = check_real("stiffness", stiffness, low=0.0, low_open=True, unit="N/m")
        self.damping = check_real("damping", damping, low=0.0, low_open=True, unit="N s/m")

    @abstractmethod
    def make_panel(self) -> SpringSlider:
        """The spring-loaded panel (its fixed surroundings are added by ``build_fixed``)."""

    @abstractmethod
    def build_fixed(self) -> None:
        """Add the fixed geometry (walls) to the scene."""

    @abstractmethod
    def sample_object(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The object's start position and goal."""

    def build(self) -> None:
        self.object: Region = self.scene.add_region(self.scene.make_object("object0", palette_rgba(0)))
        self.build_fixed()
        self.panel = self.make_panel()  # region 1, after the object: the scene keeps regions in the order added
        self.scene.add_region(self.panel)
        # The joint carries the panel; letting it also rub on the walls it overlaps or the table it stands on would only
        # add friction (with the hard panel contacts, enough to jam it).
        for support in ("world", "table"):
            if self.scene.spec.body(support) is not None:
                self.scene.spec.add_exclude(bodyname1=f"{self.panel.name}/panel", bodyname2=support)

    @property
    def required_regions(self) -> np.ndarray:
        return np.array([True, False])

    def robot_start_ok(self, position: np.ndarray) -> bool:
        knob = self.panel.closed_position + self.panel.knob_offset
        return bool(np.linalg.norm(position[:2] - knob[:2]) > 0.06)

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The object's start (the panel is not placeable: it starts closed), and the goals of object and panel."""
        start, goal = self.sample_object(rng)
        return np.array([start]), np.array([goal, self.panel.open_goal()])
