"""Agents of a joint action space: agent ``i`` owns the slice ``[i * a, (i + 1) * a)`` of ``Box(N * a)``."""

from __future__ import annotations

from gymnasium import spaces


def agent_action_dim(action_space: spaces.Space, n_agents: int) -> int:
    """Per-agent action width ``a`` of a joint ``Box(N * a)`` action space, with a clear error otherwise.

    :param action_space: the joint action space
    :param n_agents: the number of agents ``N``
    :return: ``a``
    """
    if not isinstance(action_space, spaces.Box) or len(action_space.shape) != 1:
        raise ValueError(f"the joint action space must be a flat Box of N agents' slices, got {action_space}")
    if n_agents < 1 or action_space.shape[0] % n_agents != 0:
        raise ValueError(f"joint action width {action_space.shape[0]} is not a multiple of the {n_agents} agents")
    return action_space.shape[0] // n_agents
