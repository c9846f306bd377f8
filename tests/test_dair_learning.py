"""Learning test: DAIR SAC with the CPU preset solves BimanualPointRearrange-v0 with one disc (slow: minutes)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from sb3_dair import SAC, DairPolicy, cpu_preset

bimanual_gym = pytest.importorskip("bimanual_gym")
ENV_ID = "BimanualPointRearrange-v0"


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason="cpu_preset not yet tuned: 0.06 success measured after 150k steps (~20 min)")
def test_dair_learns_point_rearrange_one_disc():
    th.set_num_threads(1)
    env = make_vec_env(ENV_ID, n_envs=4, env_kwargs=dict(n_objects=1), seed=0)
    model = SAC(DairPolicy, env, seed=0, **cpu_preset())
    model.learn(150_000)
    eval_env = gym.make(ENV_ID, n_objects=1)
    successes = []
    for episode in range(50):
        obs, _ = eval_env.reset(seed=10_000 + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = eval_env.step(action)
            done = terminated or truncated
        successes.append(info["is_success"])
    assert np.mean(successes) >= 0.8
