"""Push with Door: push a block through a spring-loaded sliding door (paper appendix A, Figure 1 (a))."""

from __future__ import annotations

import numpy as np

from bimanual_gym.regions import BOX, SpringSlider, stiff_contact
from bimanual_gym.tasks.slider import SliderTask

DOOR_RGBA = (0.55, 0.35, 0.2, 1.0)


class PushDoor(SliderTask):
    """A wall along ``x = 0`` splits the table; its ``gap``-wide centre is closed by a door that slides along ``+y``
    on a spring. The block starts on one side and its goal is on the other (random side), both in the object circle.

    The door has a knob at its leading (``+y``) end (Fetch: a post on top, above the 5 cm wall; mass points: a tab
    across the wall) that a robot pushes along ``+y`` and must hold while the other robot pushes the block through;
    held open, the knob and the holding robot are clear of the gap. With ``travel`` 16 cm the door
    counts as open (knob within the success threshold of fully open) when at least 11 cm of the gap are free.
    """

    gap = 0.12
    wall_half_thickness = 0.01
    #: Fetch wall and door height: well above the 5 cm block, so that a hard push cannot tip it over the door
    wall_height = 0.08

    def _height(self) -> tuple[float, float]:
        """Centre height and half height of wall and door."""
        capabilities = self.scene.capabilities
        if capabilities.planar:  # as high as the disc, which moves in the plane
            radius = capabilities.object_half_size
            return radius, radius
        return self.scene.table_top + self.wall_height / 2, self.wall_height / 2

    def build_fixed(self) -> None:
        z, half_h = self._height()
        half_y = self.scene.table_size[1] / 2
        length = (half_y - self.gap / 2) / 2
        for name, y in (("wall/door-", -(self.gap / 2 + length)), ("wall/door+", self.gap / 2 + length)):
            self.scene.spec.worldbody.add_geom(
                name=name, type=BOX, pos=[0, y, z], size=[self.wall_half_thickness, length, half_h],
                rgba=[0.7, 0.7, 0.7, 1], **stiff_contact(self.scene.timestep),
            )  # fmt: skip

    def make_panel(self) -> SpringSlider:
        z, half_h = self._height()
        planar = self.scene.capabilities.planar
        if planar:  # a tab across the wall, pushable from both sides
            knob_offset, knob_half = [0, self.gap / 2 - 0.01, 0], [0.045, 0.01, half_h]
        else:  # a post on top of the door, above the wall
            knob_offset, knob_half = [0, self.gap / 2 - 0.015, half_h + 0.03], [0.012, 0.012, 0.03]
        return SpringSlider(
            "door", DOOR_RGBA, closed_position=np.array([0.0, 0.0, z]),
            panel_half_size=np.array([self.wall_half_thickness, self.gap / 2, half_h]),
            knob_offset=np.array(knob_offset), knob_half_size=np.array(knob_half), axis=np.array([0.0, 1.0, 0.0]),
            travel=self.travel, stiffness=self.stiffness, damping=self.damping, planar=planar,
        )  # fmt: skip

    def clearance(self) -> float:
        """Smallest |x| of a sampled block or goal: clear of the wall and of the knob."""
        return 0.085 if self.scene.capabilities.planar else 0.06

    def robot_start_ok(self, position: np.ndarray) -> bool:
        # A mass point moves in the plane of the wall: it must not start in it (nor against it).
        capabilities = self.scene.capabilities
        if capabilities.planar and abs(position[0]) < self.wall_half_thickness + capabilities.pusher_radius + 0.04:
            return False
        return super().robot_start_ok(position)

    def sample_object(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        side = rng.choice([-1.0, 1.0])
        clearance = self.clearance()
        start = self.scene.sample_positions(rng, 1, accept=lambda p: side * p[0] > clearance, clear_of_robots=True)
        goal = self.scene.sample_positions(rng, 1, accept=lambda p: -side * p[0] > clearance)
        return self.scene.on_table(start)[0], self.scene.on_table(goal)[0]
