"""The goal-conditioned Gymnasium env that joins a scene (robots, table, physics) and a task (regions, goals)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from bimanual_gym.checks import check_count, check_real
from bimanual_gym.contacts import ContactMonitor
from bimanual_gym.layout import EntityLayout
from bimanual_gym.rewards import REWARD_TYPES, collisions_from_info, goal_distances, goal_reward
from bimanual_gym.scenes.base import TableScene
from bimanual_gym.tasks.base import Task


class BimanualEnv(gym.Env):
    """Two (or more) robots sharing one reward on a goal-conditioned task.

    Observations follow :mod:`bimanual_gym.layout`; the action is the concatenation of every robot's slice in robot
    order, each in ``[-1, 1]`` (out-of-range values are clipped, like gymnasium-robotics' Fetch; actions of the wrong
    shape or with NaN/inf raise). Episodes never terminate early: success is reported in ``info["is_success"]`` and the
    episode is truncated after ``max_episode_steps`` (the goal-env convention that HER relies on).

    Per-step ``info`` (the signals of the paper's section 3.2 metrics):

    - ``is_success`` (float): every required region (all but helper regions such as a door) within
      ``distance_threshold`` of its goal
    - ``goal_reached`` (M,) bool: per-region success, helper regions included
    - ``gripper_region_contact`` (N, M) bool: robot ``i``'s gripper touches region ``m`` (MuJoCo contacts)
    - ``interacting`` (N,) bool: robot ``i`` touches any region this step
    - ``gripper_distance`` (float): distance between the two end effectors (minimum over pairs for N > 2)
    - ``grippers_in_contact`` (bool): two robots' grippers touch (the collision penalised by ``collision_penalty``)
    - ``robots_in_contact`` (bool): any links of two robots touch

    :param scene: an uncompiled scene
    :param task: a task built for that scene (its regions are added here)
    :param reward_type: ``"sparse"``, ``"informative"`` or ``"dense"`` (see :func:`bimanual_gym.rewards.goal_reward`)
    :param collision_penalty: subtracted from the reward on steps where the grippers touch (paper Table 3); when
        positive, ``compute_reward`` needs the step info, i.e. ``HerReplayBuffer(copy_info_dict=True)``
    :param distance_threshold: success distance between a region and its goal, m (Fetch's 5 cm by default)
    :param max_episode_steps: episode length; ``None`` uses the task's (50 x objects in the paper)
    :param render_mode: ``None``, ``"rgb_array"`` or ``"human"``
    :param width: rendered image width
    :param height: rendered image height
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        scene: TableScene,
        task: Task,
        reward_type: str = "sparse",
        collision_penalty: float = 0.0,
        distance_threshold: float = 0.05,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")
        check_real("collision_penalty", collision_penalty, low=0.0)
        check_real("distance_threshold", distance_threshold, low=0.0, low_open=True, unit="m")
        check_count("width", width)
        check_count("height", height)
        if max_episode_steps is not None:
            check_count("max_episode_steps", max_episode_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.scene, self.task = scene, task
        self.reward_type = reward_type
        self.collision_penalty = float(collision_penalty)
        self.distance_threshold = float(distance_threshold)
        task.build()
        self.model, self.data = scene.compile()
        task.bind(self.model, self.data)
        self.robots, self.regions = scene.robots, task.regions
        self.max_episode_steps = task.default_max_episode_steps if max_episode_steps is None else int(max_episode_steps)
        self.contacts = ContactMonitor(self.model, self.robots, self.regions)
        self.layout = EntityLayout(
            n_robots=len(self.robots),
            n_regions=len(self.regions),
            robot_dim=self.robots[0].state_dim,
            region_state_dim=self.regions[0].state_dim,
            goal_dim=scene.goal_dim,
        )
        self.observation_space = self.layout.make_space()
        self._slices = np.cumsum([0] + [robot.action_dim for robot in self.robots])
        self.action_space = spaces.Box(-1.0, 1.0, (int(self._slices[-1]),), dtype=np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._render_size = (width, height)
        self._steps = 0
        self._reset_done = False

    # -- gymnasium API -------------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        self.scene.reset_robots(self.np_random, self.task.robot_start_ok)
        self.task.reset(self.np_random)
        mujoco.mj_forward(self.model, self.data)
        self._steps = 0
        self._reset_done = True
        observation = self._observation()
        return observation, self._info(observation)

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        if not self._reset_done:  # goals and start poses are only sampled by reset()
            raise gym.error.ResetNeeded("call reset() before step(): the goals and start poses are set by reset()")
        action = self._check_action(action)
        for robot, start, stop in zip(self.robots, self._slices[:-1], self._slices[1:], strict=True):
            robot.set_action(action[start:stop])
        mujoco.mj_step(self.model, self.data, nstep=self.scene.n_substeps)
        self._steps += 1
        observation = self._observation()
        info = self._info(observation)
        reward = float(self.compute_reward(observation["achieved_goal"], observation["desired_goal"], info))
        if self.render_mode == "human":
            self.render()
        return observation, reward, False, self._steps >= self.max_episode_steps, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """The step reward, vectorised over leading batch dimensions (the HER contract)."""
        distances = goal_distances(achieved_goal, desired_goal, self.layout.goal_dim)
        reward = goal_reward(distances, self.distance_threshold, self.reward_type, self.task.required_regions)
        if self.collision_penalty > 0:
            reward = reward - self.collision_penalty * collisions_from_info(info, reward.shape)
        return reward

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human' to make()")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            width, height = self._render_size
            self._renderer = MujocoRenderer(
                self.model, self.data, default_cam_config=self.scene.camera_config, width=width, height=height
            )
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- helpers ---------------------------------------------------------------------------------------------------

    def _check_action(self, action: np.ndarray) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape} (robot slices in robot order), got {action.shape}"
            )
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action}")
        return np.clip(action, -1.0, 1.0)

    def _observation(self) -> dict[str, np.ndarray]:
        return {
            "robots": np.stack([robot.state() for robot in self.robots]).astype(np.float32),
            "regions": self.task.region_states().astype(np.float32),
            "achieved_goal": self.task.achieved_goal().astype(np.float32),
            "desired_goal": self.task.desired_goal().astype(np.float32),
        }

    def _info(self, observation: dict[str, np.ndarray]) -> dict[str, Any]:
        distances = goal_distances(observation["achieved_goal"], observation["desired_goal"], self.layout.goal_dim)
        reached = distances < self.distance_threshold
        touching, grippers_in_contact, robots_in_contact = self.contacts.read(self.data)
        effectors = np.stack([robot.end_effector_position() for robot in self.robots])
        pairwise = np.linalg.norm(effectors[:, None] - effectors[None], axis=-1)
        return {
            "is_success": float(reached[self.task.required_regions].all()),
            "goal_reached": reached,
            "gripper_region_contact": touching,
            "interacting": touching.any(axis=1),
            "gripper_distance": float(pairwise[np.triu_indices(len(self.robots), 1)].min()),
            "grippers_in_contact": grippers_in_contact,
            "robots_in_contact": robots_in_contact,
        }
