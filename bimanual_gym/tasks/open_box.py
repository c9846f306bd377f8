"""Open Box and Place: put a block into a box whose sliding lid is spring-loaded (paper appendix A, Figure 1 (b))."""

from __future__ import annotations

import numpy as np

from bimanual_gym.regions import BOX, SpringSlider, stiff_contact
from bimanual_gym.tasks.slider import SliderTask

LID_RGBA = (0.3, 0.55, 0.75, 1.0)


class OpenBoxPlace(SliderTask):
    """An open-topped ``2 x box_half_size`` box stands at the table centre, closed by a lid that slides along ``+x`` on
    a spring. The block starts on the table outside the box (in the object circle, ``start_clearance`` from the
    centre); its goal rests on the box floor within ``goal_jitter`` of the box centre.

    The lid's knob is a post at its ``-x`` edge; pushed ``travel`` (22 cm) along ``+x`` the lid uncovers the box, and it
    counts as open (knob within the success threshold) with at least 16 cm (nearly all) of the box uncovered. The long
    travel keeps the holding gripper 12 cm from the box centre, out of the placing arm's way.

    Needs a :class:`FetchTableScene`; spring parameters as in :class:`SliderTask`.
    """

    box_half_size = 0.08
    wall_half_thickness = 0.005
    wall_height = 0.06
    travel = 0.22
    goal_jitter = 0.02
    # half diagonal of the box plus a block half diagonal and a margin
    start_clearance = 0.08 * np.sqrt(2) + 0.045

    def build_fixed(self) -> None:
        half, t, h = self.box_half_size, self.wall_half_thickness, self.wall_height / 2
        z = self.scene.table_top + h
        for name, pos, size in (
            ("box/-x", [-half + t, 0, z], [t, half, h]),
            ("box/+x", [half - t, 0, z], [t, half, h]),
            ("box/-y", [0, -half + t, z], [half - 2 * t, t, h]),
            ("box/+y", [0, half - t, z], [half - 2 * t, t, h]),
        ):
            self.scene.spec.worldbody.add_geom(
                name=name, type=BOX, pos=pos, size=size, rgba=[0.8, 0.65, 0.45, 1], **stiff_contact(self.scene.timestep)
            )

    def make_panel(self) -> SpringSlider:
        lid_half_thickness = 0.005
        z = self.scene.table_top + self.wall_height + lid_half_thickness
        return SpringSlider(
            "lid", LID_RGBA, closed_position=np.array([0.0, 0.0, z]),
            panel_half_size=np.array([self.box_half_size, self.box_half_size, lid_half_thickness]),
            knob_offset=np.array([-self.box_half_size + 0.02, 0.0, lid_half_thickness + 0.025]),
            knob_half_size=np.array([0.012, 0.012, 0.025]), axis=np.array([1.0, 0.0, 0.0]), travel=self.travel,
            stiffness=self.stiffness, damping=self.damping,
        )  # fmt: skip

    def sample_object(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        start = self.scene.sample_positions(rng, 1, accept=lambda p: np.linalg.norm(p) > self.start_clearance)
        goal = rng.uniform(-self.goal_jitter, self.goal_jitter, size=(1, 2))
        return self.scene.on_table(start)[0], self.scene.on_table(goal)[0]
