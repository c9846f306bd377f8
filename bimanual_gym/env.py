"""The goal-conditioned Gymnasium env that joins a scene (robots, table, physics) and a task (regions, goals)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from bimanual_gym.checks import check_count, check_real
from bimanual_gym.contacts import ContactMonitor
from bimanual_gym.diagnostics import route_mujoco_warnings
from bimanual_gym.layout import EntityLayout
from bimanual_gym.rewards import REWARD_TYPES, collisions_from_info, goal_distances, norm, reward_from_reached
from bimanual_gym.robots.base import RobotGroup
from bimanual_gym.scenes.base import TableScene
from bimanual_gym.tasks.base import Task

route_mujoco_warnings()  # MuJoCo's warnings to a logger, not into MUJOCO_LOG.TXT in the working directory


class BimanualEnv(gym.Env):
    """Two (or more) robots sharing one reward on a goal-conditioned task.

    Observations follow :mod:`bimanual_gym.layout`; the action is the concatenation of every robot's slice in robot
    order, each in ``[-1, 1]`` (out-of-range values are clipped, like gymnasium-robotics' Fetch; actions of the wrong
    shape or with NaN/inf raise). Episodes never terminate early: success is reported in ``info["is_success"]`` (the
    goal-env convention that HER relies on). The env never truncates itself either: ``gym.make`` wraps it in a
    ``TimeLimit`` of ``max_episode_steps`` steps, as gymnasium-robotics does (see :mod:`bimanual_gym.registration`);
    wrap a directly constructed env yourself, ``TimeLimit(env, env.max_episode_steps)``.

    Per-step ``info`` (the signals of the paper's section 3.2 metrics):

    - ``is_success`` (float): every required region (all but helper regions such as a door) within
      ``distance_threshold`` of its goal
    - ``goal_reached`` (M,) bool: per-region success, helper regions included
    - ``gripper_region_contact`` (N, M) bool: robot ``i``'s gripper touches region ``m`` (MuJoCo contacts)
    - ``interacting`` (N,) bool: robot ``i`` touches any region this step
    - ``gripper_distance`` (float): distance between the two end effectors (minimum over pairs for N > 2)
    - ``grippers_in_contact`` (bool): two robots' grippers touch (the collision penalised by ``collision_penalty``)
    - ``robots_in_contact`` (bool): any links of two robots touch
    - ``robot_contact`` (N, N) bool: links of robots ``i`` and ``j`` touch (symmetric, false diagonal)

    Envs pickle and deep-copy (the compiled model and data travel; the scene's ``MjSpec`` is dropped after compiling
    and a renderer is rebuilt on the next ``render``).

    :param scene: an uncompiled scene
    :param task: a task built for that scene (its regions are added here)
    :param reward_type: ``"sparse"``, ``"informative"`` or ``"dense"`` (see :func:`bimanual_gym.rewards.goal_reward`)
    :param collision_penalty: subtracted from the reward on steps where the grippers touch (paper Table 2); when
        positive, ``compute_reward`` needs the step info, i.e. ``HerReplayBuffer(copy_info_dict=True)``
    :param distance_threshold: success distance between a region and its goal, m (Fetch's 5 cm by default)
    :param max_episode_steps: episode length that ``gym.make`` bounds episodes by when it is not given its own
        ``max_episode_steps``; ``None`` uses the task's (50 x objects in the paper)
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
        self.robot_group = RobotGroup.of(self.robots)
        self.action_space = spaces.Box(-1.0, 1.0, (self.robot_group.action_dim,), dtype=np.float32)
        self.render_mode = render_mode
        self._renderer = None
        self._render_size = (width, height)
        self._reset_done = False
        # Looked up once: the per-step code below runs thousands of times a second on the mass-point tasks.
        self._required = task.required_regions
        self._all_required = bool(self._required.all())
        n_robots = len(self.robots)
        # Index pairs (i < j) of robots; two robots are one pair of slices, which select without copying.
        self._robot_pairs = (slice(0, 1), slice(1, 2)) if n_robots == 2 else np.triu_indices(n_robots, 1)

    # -- gymnasium API -------------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        self.scene.reset_robots(self.np_random, self.task.robot_start_ok)
        self.task.reset(self.np_random)
        mujoco.mj_forward(self.model, self.data)
        self._reset_done = True
        observation = self._observation()
        return observation, self._info(observation)

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        if not self._reset_done:  # goals and start poses are only sampled by reset()
            raise gym.error.ResetNeeded("call reset() before step(): the goals and start poses are set by reset()")
        action = self._check_action(action)
        self.robot_group.set_actions(action)
        self.robot_group.simulate(self.scene.n_substeps)
        observation = self._observation()
        distances = self._goal_distances(observation)
        info = self._info(observation, distances)
        reward = float(self._reward(info["goal_reached"], distances, info))
        if self.render_mode == "human":
            self.render()
        return observation, reward, False, False, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """The step reward, vectorised over leading batch dimensions (the HER contract)."""
        distances = goal_distances(achieved_goal, desired_goal, self.layout.goal_dim)
        return self._reward(distances < self.distance_threshold, distances, info)

    def _reward(self, reached: np.ndarray, distances: np.ndarray, info: Any) -> np.ndarray:
        required = None if self._all_required else self._required
        reward = reward_from_reached(reached, distances, self.reward_type, required)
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

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # an OpenGL context does not travel; render() makes a new one
        return state

    # -- helpers ---------------------------------------------------------------------------------------------------

    def _check_action(self, action: np.ndarray) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape} (robot slices in robot order), got {action.shape}"
            )
        if not np.logical_and.reduce(np.isfinite(action)):
            raise ValueError(f"action must be finite, got {action}")
        return np.minimum(np.maximum(action, -1.0), 1.0)  # np.clip's result, without its Python-level dispatch

    def _observation(self) -> dict[str, np.ndarray]:
        return {
            "robots": self.robot_group.states().astype(np.float32),
            "regions": self.task.region_states().astype(np.float32),
            "achieved_goal": self.task.achieved_goal().astype(np.float32),
            "desired_goal": self.task.desired_goal().astype(np.float32),
        }

    def _goal_distances(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        return goal_distances(observation["achieved_goal"], observation["desired_goal"], self.layout.goal_dim)

    def _info(self, observation: dict[str, np.ndarray], distances: np.ndarray | None = None) -> dict[str, Any]:
        if distances is None:
            distances = self._goal_distances(observation)
        reached = distances < self.distance_threshold
        touching, interacting, grippers_in_contact, robots_in_contact, robot_contact = self.contacts.read(self.data)
        effectors = self.robot_group.end_effector_positions()
        first, second = self._robot_pairs
        return {
            "is_success": float(np.logical_and.reduce(reached if self._all_required else reached[self._required])),
            "goal_reached": reached,
            "gripper_region_contact": touching,
            "interacting": interacting,
            "gripper_distance": float(np.minimum.reduce(norm(effectors[first] - effectors[second]))),
            "grippers_in_contact": grippers_in_contact,
            "robots_in_contact": robots_in_contact,
            "robot_contact": robot_contact,
        }
