"""Same seed, same result: fixed-seed CPU training runs are bit-identical (docs/usage.md, "Reproducibility")."""

import gymnasium as gym
import torch as th

from sb3_dair import CPU_ENV_ID, SAC, cpu_env_kwargs, cpu_preset


def short_run(seed: int) -> SAC:
    """200 steps of the CPU preset, shrunk: 100 gradient steps after the first 100 env steps."""
    env = gym.make(CPU_ENV_ID, **cpu_env_kwargs())
    kwargs = cpu_preset(
        learning_starts=100, gradient_steps=1, batch_size=64, buffer_size=2_000, policy_kwargs=dict(embed_dim=16)
    )
    model = SAC("DairPolicy", env, seed=seed, device="cpu", **kwargs)
    return model.learn(200)


def test_two_runs_with_one_seed_give_identical_parameters(torch_threads):
    with torch_threads(1):
        first, second, other = short_run(0), short_run(0), short_run(1)
    assert first._n_updates == second._n_updates > 0
    params, again = first.policy.state_dict(), second.policy.state_dict()
    assert all(th.equal(params[name], again[name]) for name in params)
    assert th.equal(first.log_ent_coef, second.log_ent_coef)
    assert first.replay_buffer.observations["robots"].tobytes() == second.replay_buffer.observations["robots"].tobytes()
    assert not all(th.equal(params[name], other.policy.state_dict()[name]) for name in params)
