"""Stack Tower: build one or two towers of blocks at goal positions (paper appendix A, Figure 1 (c))."""

from __future__ import annotations

import numpy as np

from bimanual_gym.checks import check_count, check_real
from bimanual_gym.scenes.fetch_table import FetchTableScene
from bimanual_gym.tasks.base import ObjectsTask, check_object_room


class StackTower(ObjectsTask):
    """Blocks start on the table; their goals stack into ``n_towers`` towers at sampled base positions.

    Block ``k`` belongs to tower ``k % n_towers`` at level ``k // n_towers`` (level 0 rests on the table), so blocks
    are stacked in index order. With a single block the paper's first curriculum stage applies: its goal is lifted
    ``uniform(goal_height_range)`` above the table top.

    :param scene: a :class:`FetchTableScene`
    :param n_objects: number of blocks
    :param n_towers: number of towers (``2`` is the paper's "2 -> 4 (2 towers)" setting)
    :param goal_height_range: goal height range of the single-block stage, m above resting on the table
    """

    def __init__(
        self,
        scene: FetchTableScene,
        n_objects: int = 1,
        n_towers: int = 1,
        goal_height_range: tuple[float, float] = (0.0, 0.3),
    ) -> None:
        super().__init__(scene, n_objects)
        self.n_towers = check_count("n_towers", n_towers)
        if self.n_towers > self.n_objects:
            raise ValueError(f"n_towers must be <= n_objects ({self.n_objects}), got {n_towers}")
        check_object_room(scene, self.n_objects + self.n_towers, "n_objects + n_towers (blocks and tower bases)")
        try:
            low, high = goal_height_range
        except (TypeError, ValueError):
            raise TypeError(f"goal_height_range must be (low, high) in m, got {goal_height_range!r}") from None
        low = check_real("goal_height_range[0]", low, low=0.0, unit="m")
        high = check_real("goal_height_range[1]", high, low=0.0, unit="m")
        if low > high:
            raise ValueError(f"goal_height_range must be (low, high) with 0 <= low <= high, got {goal_height_range}")
        self.goal_height_range = (low, high)

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        bases = self.scene.sample_positions(rng, self.n_towers)
        starts = self.scene.on_table(self.scene.sample_positions(rng, self.n_objects, avoid=bases))
        index = np.arange(self.n_objects)
        goals = self.scene.on_table(bases[index % self.n_towers])
        goals[:, 2] += (index // self.n_towers) * 2 * self.scene.block_half_size
        if self.n_objects == 1:
            goals[0, 2] += rng.uniform(*self.goal_height_range)
        return starts, goals
