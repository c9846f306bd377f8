"""The observation contract between the bimanual_gym envs and the entity-attention networks.

Every bimanual_gym env returns a :class:`gymnasium.spaces.Dict` observation with four keys:

``robots``         ``Box(N, robot_dim)``: one row per robot entity ``s_1 .. s_N`` (joint positions and velocities,
                   end-effector position and velocity, gripper state; see each robot's ``state_layout``).
``regions``        ``Box(M, region_dim)``: the part of each interaction region's state that is *not* its position
                   (velocity, orientation, angular velocity, ...).
``achieved_goal``  ``Box(M * goal_dim,)``: the position of every interaction region, region ``m`` in
                   ``[m * goal_dim, (m + 1) * goal_dim)``.
``desired_goal``   ``Box(M * goal_dim,)``: the goal of every interaction region, same order.

The region entity ``s_{N+m}`` of the paper (position, velocity, pose and goal) is therefore
``concat(achieved_goal[m], regions[m], desired_goal[m])``. Splitting it this way keeps HER relabelling consistent
(relabelling ``desired_goal`` changes the region tokens) and stores no value twice in the replay buffer. ``N``, ``M``
and the widths are read from the observation space alone, so a network built for one ``M`` runs on any other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

OBSERVATION_KEYS = ("robots", "regions", "achieved_goal", "desired_goal")


@dataclass(frozen=True)
class EntityLayout:
    """Sizes of the entity structure of a bimanual_gym observation space.

    :param n_robots: number of robot entities ``N``
    :param n_regions: number of interaction-region entities ``M``
    :param robot_dim: width of one robot entity
    :param region_state_dim: width of one row of ``regions`` (region state without its position)
    :param goal_dim: width of one region's position / goal
    """

    n_robots: int
    n_regions: int
    robot_dim: int
    region_state_dim: int
    goal_dim: int

    @property
    def region_dim(self) -> int:
        """Width of a full region token: position, state and goal."""
        return 2 * self.goal_dim + self.region_state_dim

    @property
    def n_entities(self) -> int:
        return self.n_robots + self.n_regions

    @classmethod
    def from_space(cls, observation_space: spaces.Space) -> EntityLayout:
        """Read the layout from an observation space, with a clear error for spaces that do not follow it."""
        if not isinstance(observation_space, spaces.Dict) or set(observation_space.spaces) != set(OBSERVATION_KEYS):
            keys = list(observation_space.spaces) if isinstance(observation_space, spaces.Dict) else None
            raise ValueError(
                f"observation_space must be a Dict with exactly the keys {OBSERVATION_KEYS} (the bimanual_gym entity "
                f"layout, see bimanual_gym.layout); got {type(observation_space).__name__} with keys {keys}"
            )
        robots, regions = observation_space["robots"], observation_space["regions"]
        goal = observation_space["desired_goal"]
        if len(robots.shape) != 2 or len(regions.shape) != 2 or len(goal.shape) != 1:
            raise ValueError(
                "observation_space['robots'] and ['regions'] must be 2-D (entities x features) and "
                f"['desired_goal'] 1-D; got {robots.shape}, {regions.shape}, {goal.shape}"
            )
        n_regions = regions.shape[0]
        if n_regions == 0 or goal.shape[0] % n_regions != 0:
            raise ValueError(f"desired_goal width {goal.shape[0]} is not a multiple of the {n_regions} regions")
        if observation_space["achieved_goal"].shape != goal.shape:
            raise ValueError("observation_space['achieved_goal'] and ['desired_goal'] must have the same shape")
        return cls(
            n_robots=robots.shape[0],
            n_regions=n_regions,
            robot_dim=robots.shape[1],
            region_state_dim=regions.shape[1],
            goal_dim=goal.shape[0] // n_regions,
        )

    def region_tokens(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Assemble the full region entities ``(..., M, region_dim)`` from a (batched) numpy observation."""
        batch_shape = observation["regions"].shape[:-2]
        achieved = observation["achieved_goal"].reshape(*batch_shape, self.n_regions, self.goal_dim)
        desired = observation["desired_goal"].reshape(*batch_shape, self.n_regions, self.goal_dim)
        return np.concatenate([achieved, observation["regions"], desired], axis=-1)

    def make_space(self, bound: float = np.inf) -> spaces.Dict:
        """The observation space of this layout (used by the envs and by tests that need a space of a given size)."""
        goal_shape = (self.n_regions * self.goal_dim,)
        return spaces.Dict(
            {
                "robots": spaces.Box(-bound, bound, (self.n_robots, self.robot_dim), dtype=np.float32),
                "regions": spaces.Box(-bound, bound, (self.n_regions, self.region_state_dim), dtype=np.float32),
                "achieved_goal": spaces.Box(-bound, bound, goal_shape, dtype=np.float32),
                "desired_goal": spaces.Box(-bound, bound, goal_shape, dtype=np.float32),
            }
        )
