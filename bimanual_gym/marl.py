"""A PettingZoo view of the bimanual_gym tasks: one agent per robot, as multi-agent RL libraries expect.

.. code-block:: python

    import bimanual_gym

    env = bimanual_gym.parallel_env("BimanualPointRearrange-v0", n_objects=2, n_robots=3)
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

Agents ``robot_0 .. robot_{N-1}`` act with their robot's slice of the joint action. Every agent observes the whole
entity observation (the Dict of :mod:`bimanual_gym.layout`: DAIR's agents see every entity) and receives the shared
reward; episodes end for all agents together at the time limit (``truncations``, the envs never terminate). Agent
``i``'s info holds the task-level flags (``is_success``, ``goal_reached``, ``gripper_distance``,
``grippers_in_contact``, ``robots_in_contact``) and its robot's own interaction flags: ``interacting`` (bool),
``gripper_region_contact`` (M,) and ``robot_contact`` (N,), row ``i`` of the env's matrices.

Needs ``pettingzoo`` (``pip install sb3-dair[marl]``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from bimanual_gym.registration import ENV_IDS

try:
    from pettingzoo import ParallelEnv
except ImportError as error:  # pragma: no cover - exercised only without the extra
    raise ImportError("bimanual_gym.parallel_env needs PettingZoo: pip install sb3-dair[marl]") from error

SHARED_INFO_KEYS = ("is_success", "goal_reached", "gripper_distance", "grippers_in_contact", "robots_in_contact")
ROBOT_INFO_KEYS = ("gripper_region_contact", "robot_contact")


def parallel_env(env_id: str, **kwargs: Any) -> BimanualParallelEnv:
    """A :class:`BimanualParallelEnv` over ``gym.make(env_id, **kwargs)``.

    :param env_id: a registered bimanual_gym ID (see :data:`bimanual_gym.ENV_IDS`)
    :param kwargs: passed to ``gym.make`` (``max_episode_steps``, ``n_objects``, ``render_mode``, ...)
    """
    if env_id not in ENV_IDS:
        raise ValueError(f"env_id must be one of {ENV_IDS}, got {env_id!r}")
    return BimanualParallelEnv(gym.make(env_id, **kwargs))


class BimanualParallelEnv(ParallelEnv):
    """One PettingZoo agent per robot of a bimanual_gym env (see the module docstring for the conventions).

    :param env: a bimanual_gym env as ``gym.make`` returns it (its ``TimeLimit`` ends the episodes)
    """

    def __init__(self, env: gym.Env) -> None:
        self.env = env
        inner = env.unwrapped
        self.possible_agents = [f"robot_{index}" for index in range(len(inner.robots))]
        self.agents: list[str] = []
        self._observation: dict[str, np.ndarray] | None = None
        self._slices = dict(zip(self.possible_agents, inner.robot_group.action_slices, strict=True))
        self._observation_space = env.observation_space
        self._action_spaces = {
            agent: spaces.Box(-1.0, 1.0, (part.stop - part.start,), dtype=np.float32)
            for agent, part in self._slices.items()
        }
        self.render_mode = env.render_mode
        self.metadata = {"name": f"bimanual_gym/{env.spec.id if env.spec else type(inner).__name__}",
                         "render_modes": inner.metadata["render_modes"], "is_parallelizable": True}  # fmt: skip

    def observation_space(self, agent: str) -> spaces.Dict:
        self._check_agent(agent)
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        observation, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        self._observation = observation
        return self._per_agent(observation, self.agents), self._agent_infos(info, self.agents)

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("the episode is over: call reset() before step()")
        if set(actions) != set(self.agents):
            raise ValueError(f"actions must hold one action for each of {self.agents}, got {sorted(actions)}")
        joint = np.zeros(self.env.action_space.shape, dtype=np.float32)
        for agent, action in actions.items():
            action = np.asarray(action, dtype=np.float32)
            if action.shape != self._action_spaces[agent].shape:
                raise ValueError(f"the action of {agent} must have shape {self._action_spaces[agent].shape}, "
                                 f"got {action.shape}")  # fmt: skip
            joint[self._slices[agent]] = action
        observation, reward, terminated, truncated, info = self.env.step(joint)
        self._observation = observation
        agents = self.agents
        if terminated or truncated:
            self.agents = []
        return (
            self._per_agent(observation, agents),
            dict.fromkeys(agents, float(reward)),
            dict.fromkeys(agents, bool(terminated)),
            dict.fromkeys(agents, bool(truncated)),
            self._agent_infos(info, agents),
        )

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def state(self) -> np.ndarray:
        """The global state: the latest entity observation, flattened by ``gymnasium.spaces.flatten``."""
        if self._observation is None:
            raise RuntimeError("call reset() before state()")
        return spaces.flatten(self._observation_space, self._observation)

    # -- helpers ---------------------------------------------------------------------------------------------------

    def _check_agent(self, agent: str) -> None:
        if agent not in self._slices:
            raise ValueError(f"agent must be one of {self.possible_agents}, got {agent!r}")

    @staticmethod
    def _per_agent(observation: dict[str, np.ndarray], agents: list[str]) -> dict[str, dict[str, np.ndarray]]:
        # Each agent gets its own arrays, so that changing one agent's observation leaves the others' alone.
        return {agent: {key: value.copy() for key, value in observation.items()} for agent in agents}

    def _agent_infos(self, info: dict[str, Any], agents: list[str]) -> dict[str, dict[str, Any]]:
        shared = {key: info[key] for key in SHARED_INFO_KEYS}
        infos = {}
        for agent in agents:
            index = self.possible_agents.index(agent)
            own = {key: info[key][index].copy() for key in ROBOT_INFO_KEYS}
            infos[agent] = {**shared, "interacting": bool(info["interacting"][index]), **own}
        return infos
