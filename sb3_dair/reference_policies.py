"""Policies that learn nothing, for the chance level of a task's criteria: a trained model's success means little
until it is compared with what uniform random actions (or no motion at all) reach on the same episodes.

Both have the ``predict`` of an SB3 model, so :func:`sb3_dair.evaluation.evaluate_episodes` scores them like one
(``python -m sb3_dair chance``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

#: the reference policies, by name: uniform random actions, or the zero action (no motion) at every step
REFERENCE_POLICIES = ("random", "zero")


class ReferencePolicy:
    """Uniform random actions in a ``Box`` action space (from their own seeded generator, so that a score is
    reproducible), or the zero action at every step.

    :param action_space: the env's action space (a bounded ``Box``)
    :param kind: one of :data:`REFERENCE_POLICIES`
    :param seed: seed of the random actions' generator
    """

    def __init__(self, action_space: spaces.Space, kind: str = "random", seed: int = 0) -> None:
        if kind not in REFERENCE_POLICIES:
            raise ValueError(f"kind must be one of {REFERENCE_POLICIES}, got {kind!r}")
        if not isinstance(action_space, spaces.Box) or not action_space.is_bounded():
            raise ValueError(f"action_space must be a bounded Box, got {action_space}")
        if kind == "zero" and not action_space.contains(np.zeros(action_space.shape, action_space.dtype)):
            raise ValueError(f"the zero action is outside the action space {action_space}")
        self.action_space = action_space
        self.kind = kind
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        """The next action (``observation``, ``state``, ``episode_start`` and ``deterministic`` are ignored), as
        SB3's ``(action, state)`` pair."""
        space = self.action_space
        if self.kind == "zero":
            return np.zeros(space.shape, space.dtype), None
        return self.rng.uniform(space.low, space.high).astype(space.dtype), None
