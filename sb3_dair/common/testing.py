"""Tiny dependency-free goal envs with the bimanual_gym entity layout, for the tests of every multi-agent algorithm:
:class:`FakeEntityGoalEnv` (any number of points and discs: shapes, sizes, smoke runs) and
:class:`CooperativePointGoalEnv` (one point that only both agents together can steer: learning tests)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from bimanual_gym.layout import EntityLayout


class FakeEntityGoalEnv(gym.Env):
    """``N`` points on a plane carrying ``M`` discs to goals (a disc within ``grab_radius`` of a point follows it).

    Robot entity: position and velocity (4); region state: velocity (2); goal: 2-D position. Sparse shared reward
    ``-1`` until every disc is within ``0.05`` of its goal. ``compute_reward`` is vectorised (SB3 HER contract).

    :param n_agents: number of points ``N``
    :param n_regions: number of discs ``M``
    :param action_dim: per-agent action width (first two components move the point)
    :param max_steps: episode length
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, n_agents: int = 2, n_regions: int = 2, action_dim: int = 2, max_steps: int = 20) -> None:
        self.layout = EntityLayout(n_agents, n_regions, robot_dim=4, region_state_dim=2, goal_dim=2)
        self.observation_space = self.layout.make_space(bound=10.0)
        self.action_space = spaces.Box(-1.0, 1.0, (n_agents * action_dim,), dtype=np.float32)
        self.action_dim, self.max_steps, self.grab_radius = action_dim, max_steps, 0.1
        self._points = self._vel = self._discs = self._disc_vel = self._goals = None
        self._t = 0

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            "robots": np.concatenate([self._points, self._vel], axis=1).astype(np.float32),
            "regions": self._disc_vel.astype(np.float32),
            "achieved_goal": self._discs.reshape(-1).astype(np.float32),
            "desired_goal": self._goals.reshape(-1).astype(np.float32),
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        n, m = self.layout.n_robots, self.layout.n_regions
        self._points = self.np_random.uniform(-0.3, 0.3, (n, 2))
        self._vel = np.zeros((n, 2))
        self._discs = self.np_random.uniform(-0.3, 0.3, (m, 2))
        self._disc_vel = np.zeros((m, 2))
        self._goals = self.np_random.uniform(-0.3, 0.3, (m, 2))
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        action = np.clip(np.asarray(action, dtype=np.float64), -1, 1).reshape(self.layout.n_robots, self.action_dim)
        delta = 0.05 * action[:, :2]
        near = np.linalg.norm(self._discs[:, None] - self._points[None], axis=-1) < self.grab_radius  # (M, N)
        carrier = np.where(near.any(1), near.argmax(1), -1)
        self._disc_vel = np.where(carrier[:, None] >= 0, delta[np.maximum(carrier, 0)], 0.0)
        self._discs = self._discs + self._disc_vel
        self._points, self._vel = self._points + delta, delta
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}))
        info = {"is_success": reward == 0.0}
        return obs, reward, False, self._t >= self.max_steps, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        shape = achieved_goal.shape[:-1]
        diff = (achieved_goal - desired_goal).reshape(*shape, self.layout.n_regions, self.layout.goal_dim)
        return -(np.linalg.norm(diff, axis=-1) > 0.05).any(-1).astype(np.float32)


class CooperativePointGoalEnv(FakeEntityGoalEnv):
    """One 2-D point (the region) must reach a goal; agent 0's first action component moves it along x and agent 1's
    second component along y, so both agents are needed (the other two components are distractors).

    Robot entity: the point's position (2, the same for both agents); region state: its velocity. The sparse reward
    and ``compute_reward`` are :class:`FakeEntityGoalEnv`'s with one disc (``-(distance > 0.05)``).

    :param max_steps: episode length
    :param goal_range: goals are drawn uniformly from ``[-goal_range, goal_range]^2``
    """

    step_size = 0.1

    def __init__(self, max_steps: int = 10, goal_range: float = 0.3) -> None:
        super().__init__(n_agents=2, n_regions=1, action_dim=2, max_steps=max_steps)
        self.layout = EntityLayout(n_robots=2, n_regions=1, robot_dim=2, region_state_dim=2, goal_dim=2)
        self.observation_space = self.layout.make_space()
        self.goal_range = goal_range

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            "robots": np.stack([self.position, self.position]).astype(np.float32),
            "regions": self.velocity[None].astype(np.float32),
            "achieved_goal": self.position.astype(np.float32),
            "desired_goal": self.goal.astype(np.float32),
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        gym.Env.reset(self, seed=seed)
        self.position = np.zeros(2)
        self.velocity = np.zeros(2)
        self.goal = self.np_random.uniform(-self.goal_range, self.goal_range, 2)
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        action = np.clip(action, -1.0, 1.0)
        self.velocity = self.step_size * np.array([action[0], action[3]])
        self.position = self.position + self.velocity
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}))
        return obs, reward, False, self._t >= self.max_steps, {"is_success": reward == 0.0}
