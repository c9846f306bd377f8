"""Learning test: DAIR SAC with the CPU preset solves the CPU-sized BimanualPointRearrange-v0 (slow: ~20 minutes)."""

import gymnasium as gym
import pytest
from stable_baselines3.common.env_util import make_vec_env

from sb3_dair import CPU_ENV_ID, CPU_N_ENVS, SAC, DairPolicy, cpu_env_kwargs, cpu_preset
from sb3_dair.evaluation import evaluate_bimanual

pytest.importorskip("bimanual_gym")


@pytest.mark.slow
def test_dair_learns_cpu_sized_point_rearrange(torch_threads):
    # docs/dair.md: this run (the README main job, seed 0) measured 0.94 deterministic success; seeds 2, 3: 0.9.
    env = make_vec_env(CPU_ENV_ID, n_envs=CPU_N_ENVS, env_kwargs=cpu_env_kwargs(), seed=0)
    model = SAC(DairPolicy, env, seed=0, **cpu_preset())
    with torch_threads(2):  # the README main job's thread count
        model.learn(120_000)
    summary = evaluate_bimanual(model, gym.make(CPU_ENV_ID, **cpu_env_kwargs()), 50, seed=10_000)
    assert summary["success_rate"] >= 0.7, summary
