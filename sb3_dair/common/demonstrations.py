"""Scripted demonstrations in an off-policy model's replay buffer, before it learns.

The episodes of the task's scripted two-robot controller (:func:`bimanual_gym.scripted.make_controller`) are stepped
through the model's own training env and stored exactly as SB3's rollout collection stores its own transitions
(``OffPolicyAlgorithm._store_transition``: terminal observations, HER's episode bookkeeping), so HER relabels them
like any other episode. Their env steps count in ``model.num_timesteps``, so a budget includes them. The paper does
not use demonstrations: this is a lever for small budgets, to be reported as such.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from bimanual_gym.env import BimanualEnv
from bimanual_gym.scripted import make_controller


def add_scripted_demonstrations(model: OffPolicyAlgorithm, n_episodes: int) -> dict[str, int]:
    """Run ``n_episodes`` episodes of the scripted controller on ``model``'s training env and store every transition
    in its replay buffer; the env then goes on from the next episode's first observation when ``model.learn``
    continues (``reset_num_timesteps=False``).

    :param model: an off-policy model whose env is a :class:`~stable_baselines3.common.vec_env.DummyVecEnv` of
        bimanual_gym envs (the controller reads each env's task)
    :param n_episodes: episodes to add, a multiple of the env count (all envs run whole episodes side by side)
    :return: ``episodes``, ``env_steps`` (added to ``model.num_timesteps``) and ``successes`` (episodes whose last
        step reported ``is_success``)
    """
    env = model.get_env()
    if model.get_vec_normalize_env() is not None:
        raise TypeError("scripted demonstrations do not support VecNormalize: the controller reads raw observations")
    if not isinstance(env, DummyVecEnv):
        raise TypeError(f"scripted demonstrations need a DummyVecEnv (the controller reads each env), got {env!r}")
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 0:
        raise ValueError(f"n_episodes must be an integer >= 0, got {n_episodes!r}")
    if n_episodes % env.num_envs:
        raise ValueError(f"n_episodes must be a multiple of the env count {env.num_envs}, got {n_episodes}")
    envs = [_bimanual(wrapped) for wrapped in env.envs]
    steps = successes = 0
    observations = env.reset()
    for _ in range(n_episodes // env.num_envs):
        controllers = [make_controller(unwrapped, _one(observations, i)) for i, unwrapped in enumerate(envs)]
        dones = np.zeros(env.num_envs, dtype=bool)
        model._last_obs = observations  # type: ignore[assignment]  # what _store_transition stores as obs
        while not dones.any():
            actions = np.stack([controller(_one(observations, i)) for i, controller in enumerate(controllers)])
            observations, rewards, dones, infos = env.step(actions)
            # Episodes have a fixed length (the envs never terminate, the TimeLimit truncates), so all end together.
            if dones.any() and not dones.all():
                raise RuntimeError(f"the envs' episodes ended at different steps ({dones}): they must share a length")
            model._store_transition(model.replay_buffer, model.policy.scale_action(actions), observations, rewards,
                                    dones, infos)  # type: ignore[arg-type]  # fmt: skip
            model.num_timesteps += env.num_envs
            steps += env.num_envs
        successes += sum(bool(info.get("is_success", False)) for info in infos)
    model._last_episode_starts = np.ones(env.num_envs, dtype=bool)
    return {"episodes": n_episodes, "env_steps": steps, "successes": successes}


def _bimanual(wrapped: Any) -> BimanualEnv:
    unwrapped = wrapped.unwrapped
    if not isinstance(unwrapped, BimanualEnv):
        raise TypeError(f"scripted demonstrations need bimanual_gym envs, got {type(unwrapped).__name__}")
    return unwrapped


def _one(observations: dict[str, np.ndarray], index: int) -> dict[str, np.ndarray]:
    return {key: value[index] for key, value in observations.items()}
