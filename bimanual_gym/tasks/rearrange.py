"""Rearrange: move every object to its own goal on the table (paper appendix A, Figure 1 (d))."""

from __future__ import annotations

import numpy as np

from bimanual_gym.tasks.base import ObjectsTask


class Rearrange(ObjectsTask):
    """Objects and goals sampled without overlap in the object circle; pushing and grasping are both allowed.

    A goal is never sampled within ``min_object_separation`` of its own object's start, so no object starts solved.
    """

    max_tries = 1000

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        starts = self.scene.sample_positions(rng, self.n_objects, clear_of_robots=True)
        for _ in range(self.max_tries):
            goals = self.scene.sample_positions(rng, self.n_objects)
            if np.all(np.linalg.norm(goals - starts, axis=1) >= self.scene.min_object_separation):
                return self.scene.on_table(starts), self.scene.on_table(goals)
        raise ValueError(f"could not sample goals away from their objects for n_objects={self.n_objects}")
