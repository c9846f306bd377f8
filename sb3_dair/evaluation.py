"""Deterministic evaluation episodes of any SB3 model on a bimanual_gym env, scored with the paper's criteria."""

from __future__ import annotations

import gymnasium as gym
from stable_baselines3.common.base_class import BaseAlgorithm
from tqdm import tqdm

from bimanual_gym.metrics import DEFAULT_CONFLICT_DISTANCE, episode_metrics, summarize


def evaluate_bimanual(
    model: BaseAlgorithm,
    env: gym.Env,
    n_episodes: int = 50,
    seed: int | None = 0,
    deterministic: bool = True,
    conflict_distance: float = DEFAULT_CONFLICT_DISTANCE,
    progress_bar: bool = False,
) -> dict[str, float | int]:
    """Run ``n_episodes`` episodes and return :func:`bimanual_gym.metrics.summarize` of them.

    :param model: any SB3 model whose observation space matches ``env``
    :param env: a (single, non-vectorised) bimanual_gym env
    :param n_episodes: number of episodes
    :param seed: seed of the first episode (episode ``k`` uses ``seed + k``); ``None`` for unseeded resets
    :param deterministic: use the deterministic action
    :param conflict_distance: see :func:`bimanual_gym.metrics.episode_metrics`
    :param progress_bar: show a tqdm bar
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    results = []
    for episode in tqdm(range(n_episodes), disable=not progress_bar, desc="evaluation"):
        observation, _ = env.reset(seed=None if seed is None else seed + episode)
        infos, done = [], False
        while not done:
            action, _ = model.predict(observation, deterministic=deterministic)
            observation, _, terminated, truncated, info = env.step(action)
            infos.append(info)
            done = terminated or truncated
        results.append(episode_metrics(infos, conflict_distance))
    return summarize(results)
