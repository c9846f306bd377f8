"""What a DAIR / Attention model's actor attends to, summarised over deterministic episodes.

A heatmap (``python -m sb3_dair heatmap``) shows one episode; these statistics cover many, so that two models (e.g.
DAIR and Attention, or one model per seed) can be compared by number:

- ``dair_penalty``: the value of the paper's regulariser (eq. 6, :func:`sb3_dair.dair.networks.dair_penalty`) summed
  over the robots, mean per step: 0 when no two robots' attention overlaps, ``N (N - 1)`` at most;
- ``max_weight``: the largest weight of a robot's attention, mean over robots and steps (1: saturated, one-hot);
- ``entropy``: of a robot's attention in nats, mean over robots and steps (0: one-hot; ``log(N + M)``: uniform);
- ``self_weight``, ``robots_weight``, ``regions_weight``: the mean share a robot gives itself, the other robots and
  the regions (objects, door, lid...); they sum to 1;
- ``same_top``: the fraction of (step, pair of robots) where both robots' largest weight is on the same entity.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_dair.dair.networks import dair_penalty
from sb3_dair.evaluation import run_episode

#: the statistics :func:`attention_statistics` returns, in table order
ATTENTION_STATISTICS = (
    "dair_penalty",
    "max_weight",
    "entropy",
    "self_weight",
    "robots_weight",
    "regions_weight",
    "same_top",
)


def attention_statistics(attention: np.ndarray) -> dict[str, float]:
    """The statistics of the module docstring for attention recorded over steps.

    :param attention: ``(T, N, N + M)`` attention probabilities of ``N`` robots over the ``N`` robot entities (in
        robot order) and ``M`` regions, e.g. the ``attention`` of :func:`sb3_dair.evaluation.run_episode` or several
        episodes' concatenated along the first axis
    :return: one float per name of :data:`ATTENTION_STATISTICS`
    """
    attention = np.asarray(attention, dtype=np.float64)
    if attention.ndim != 3 or attention.shape[0] == 0 or attention.shape[2] <= attention.shape[1]:
        raise ValueError(f"attention must have the shape (T >= 1, N, N + M) with M >= 1, got {attention.shape}")
    n_robots = attention.shape[1]
    robots = np.arange(n_robots)
    own = attention[:, robots, robots]
    robot_part = attention[:, :, :n_robots].sum(-1)
    top = attention.argmax(-1)
    pairs = [(i, j) for i in range(n_robots) for j in range(i + 1, n_robots)]
    same_top = np.mean([top[:, i] == top[:, j] for i, j in pairs]) if pairs else float("nan")
    with np.errstate(divide="ignore", invalid="ignore"):
        entropy = -np.where(attention > 0, attention * np.log(attention), 0.0).sum(-1)
    return {
        "dair_penalty": float(dair_penalty(th.from_numpy(attention)).sum(-1).mean()),
        "max_weight": float(attention.max(-1).mean()),
        "entropy": float(entropy.mean()),
        "self_weight": float(own.mean()),
        "robots_weight": float((robot_part - own).mean()),
        "regions_weight": float((1.0 - robot_part).mean()),
        "same_top": float(same_top),
    }


def attention_over_episodes(model: BaseAlgorithm, env: gym.Env, n_episodes: int, seed: int) -> dict[str, Any]:
    """:func:`attention_statistics` of ``n_episodes`` deterministic episodes on env seeds ``seed + k``.

    :param model: a DAIR / Attention model (``get_attention``), loaded for ``env``
    :param env: a single (non-vectorised) bimanual_gym env
    :return: the statistics, with ``episodes`` and ``steps`` (how many steps they cover)
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    recorded = [run_episode(model, env, seed + k, attention=True).attention for k in range(n_episodes)]
    attention = np.concatenate(recorded)
    return {**attention_statistics(attention), "episodes": n_episodes, "steps": len(attention)}
