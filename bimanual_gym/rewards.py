"""Goal rewards shared by every task, vectorised for SB3's HerReplayBuffer."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

REWARD_TYPES = ("sparse", "informative", "dense")
#: the ``info`` key the collision penalty reads
COLLISION_KEY = "grippers_in_contact"


def norm(vectors: np.ndarray) -> np.ndarray:
    """Euclidean norms over the last axis: ``np.linalg.norm(vectors, axis=-1)``, the same operations without its
    Python-level argument handling (it costs more than the arithmetic on the few vectors of one env step)."""
    return np.sqrt(np.add.reduce(vectors * vectors, axis=-1))


def goal_distances(achieved_goal: np.ndarray, desired_goal: np.ndarray, goal_dim: int) -> np.ndarray:
    """Per-region Euclidean distances ``(..., M)`` between flat goal vectors ``(..., M * goal_dim)``."""
    delta = np.subtract(achieved_goal, desired_goal, dtype=np.float64)  # both cast to float64 first
    return norm(delta.reshape((*delta.shape[:-1], -1, goal_dim)))


def goal_reward(
    distances: np.ndarray, distance_threshold: float, reward_type: str, required: np.ndarray | None = None
) -> np.ndarray:
    """``sparse``: 1 when every *required* region is within the threshold of its goal, else 0. ``informative``: 1 per
    region within the threshold, required or not (the paper's informative reward: e.g. +1 for the open door).
    ``dense``: minus the summed distances of the required regions (for debugging).

    :param required: ``(M,)`` bool mask of the regions whose goals define success; ``None``: all of them
    """
    return reward_from_reached(distances < distance_threshold, distances, reward_type, required)


def reward_from_reached(
    reached: np.ndarray, distances: np.ndarray, reward_type: str, required: np.ndarray | None = None
) -> np.ndarray:
    """:func:`goal_reward` given ``reached = distances < distance_threshold`` (the env's step has it already).

    Reductions go straight to the ufuncs (``np.logical_and.reduce`` is ``ndarray.all`` without its Python-level
    wrapper), which matters at one call per env step.
    """
    if reward_type == "informative":
        return np.add.reduce(reached, axis=-1).astype(np.float64)
    if reward_type == "sparse":
        return np.logical_and.reduce(_select(reached, required), axis=-1).astype(np.float64)
    if reward_type == "dense":
        return -np.add.reduce(_select(distances, required), axis=-1)
    raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")


def _select(values: np.ndarray, required: np.ndarray | None) -> np.ndarray:
    """The required regions' entries (last axis) of ``values``."""
    return values if required is None else values.compress(required, axis=-1)


def collisions_from_info(info: Mapping | np.ndarray | list, batch_shape: tuple[int, ...]) -> np.ndarray:
    """The ``grippers_in_contact`` flags of a step's info dict or of a batch of them, as floats of ``batch_shape``."""
    try:
        if isinstance(info, Mapping):
            flags = np.asarray(info[COLLISION_KEY], dtype=np.float64)
        else:
            flags = np.array([item[COLLISION_KEY] for item in np.asarray(info, dtype=object).ravel()], dtype=float)
    except (KeyError, TypeError) as error:
        raise ValueError(
            f"collision_penalty > 0 makes the reward depend on info[{COLLISION_KEY!r}], which this compute_reward call "
            "did not receive. With SB3's HerReplayBuffer pass replay_buffer_kwargs=dict(copy_info_dict=True, ...)."
        ) from error
    if flags.size == 1:
        return np.full(batch_shape, float(flags.ravel()[0]))
    return flags.reshape(batch_shape)
