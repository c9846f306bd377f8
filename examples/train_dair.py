"""Train DAIR SAC on the two-mass-point Rearrange task with the CPU preset, save the model and report success.

python examples/train_dair.py                        # 1 disc, a few minutes on 2 CPU cores
python examples/train_dair.py --dair-coef 0          # the paper's "Attention" baseline
python examples/train_dair.py --n-objects 2 --total-timesteps 300000
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import SAC, DairPolicy, cpu_preset


@dataclass
class Args:
    env_id: str = "BimanualPointRearrange-v0"
    n_objects: int = 1
    total_timesteps: int = 60_000
    n_envs: int = 4
    dair_coef: float = 0.05
    embed_dim: int = 64
    seed: int = 0
    threads: int = 1
    eval_episodes: int = 50
    save_path: str = "dair_point_rearrange"


def parse_args() -> Args:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for field in dataclasses.fields(Args):
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=type(field.default), default=field.default)
    return Args(**vars(parser.parse_args()))


def evaluate(model: SAC, env: gym.Env, episodes: int, seed: int) -> float:
    successes = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes.append(float(info["is_success"]))
    return float(np.mean(successes))


def main() -> None:
    args = parse_args()
    th.set_num_threads(args.threads)
    env_kwargs = dict(n_objects=args.n_objects)
    env = make_vec_env(args.env_id, n_envs=args.n_envs, env_kwargs=env_kwargs, seed=args.seed)
    preset = cpu_preset(dair_coef=args.dair_coef, policy_kwargs=dict(embed_dim=args.embed_dim))
    model = SAC(DairPolicy, env, seed=args.seed, verbose=1, **preset)

    start = time.perf_counter()
    model.learn(args.total_timesteps)
    minutes = (time.perf_counter() - start) / 60
    model.save(args.save_path)

    success = evaluate(model, gym.make(args.env_id, **env_kwargs), args.eval_episodes, seed=10_000)
    print(f"trained {args.total_timesteps} steps in {minutes:.1f} min; saved to {args.save_path}.zip")
    print(f"deterministic success over {args.eval_episodes} episodes: {success:.2f}")


if __name__ == "__main__":
    main()
