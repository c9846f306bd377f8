"""Train DAIR SAC on the two-mass-point Rearrange task with the CPU preset, save the model and report the paper's
criteria (success, domination, conflict, finish steps) on deterministic evaluation episodes.

The task is ``BimanualPointRearrange-v0`` in its CPU-sized configuration ``sb3_dair.cpu_env_kwargs()`` (one disc,
12 cm object circle, points starting near the centre, 30 steps per disc).

python examples/train_dair.py                        # the README's main job: 1 disc, minutes on 2 CPU cores
python examples/train_dair.py --dair-coef 0          # the paper's "Attention" baseline
python examples/train_dair.py --n-objects 2 --total-timesteps 300000
python examples/train_dair.py --n-robots 3 --total-timesteps 30000   # three mass points (robot 2 at a short end)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import CPU_ENV_ID, CPU_N_ENVS, SAC, DairPolicy, cpu_env_kwargs, cpu_preset
from sb3_dair.callbacks import AtomicCheckpointCallback, BimanualMetricsCallback
from sb3_dair.common.provenance import system_info
from sb3_dair.evaluation import evaluate_bimanual
from sb3_dair.tools.files import atomic_write_text
from sb3_dair.tools.slim_model import save_model


@dataclass
class Args:
    env_id: str = CPU_ENV_ID
    n_objects: int = 1
    n_robots: int = 2
    total_timesteps: int = 120_000
    n_envs: int = CPU_N_ENVS
    dair_coef: float = 0.05
    embed_dim: int = 64
    seed: int = 0
    num_threads: int = 2
    eval_episodes: int = 50
    output_dir: str = "outputs/dair_point_rearrange"


def parse_args() -> Args:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for field in dataclasses.fields(Args):
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=type(field.default), default=field.default)
    return Args(**vars(parser.parse_args()))


def main() -> None:
    args = parse_args()
    th.set_num_threads(args.num_threads)
    output = Path(args.output_dir)
    env_kwargs = cpu_env_kwargs(n_objects=args.n_objects)
    if args.n_robots != 2:  # mass points only: robots 2 and 3 stand at the table's short ends
        env_kwargs["n_robots"] = args.n_robots
    env = make_vec_env(args.env_id, n_envs=args.n_envs, env_kwargs=env_kwargs, seed=args.seed)
    preset = cpu_preset(dair_coef=args.dair_coef, policy_kwargs=dict(embed_dim=args.embed_dim))
    model = SAC(DairPolicy, env, seed=args.seed, verbose=0, **preset)
    model.set_logger(configure(str(output), ["csv"]))  # progress.csv: input of `python -m sb3_dair curves`

    callbacks = [
        BimanualMetricsCallback(),
        AtomicCheckpointCallback(save_freq=max(10_000 // args.n_envs, 1), save_path=str(output / "checkpoints")),
    ]
    start = time.perf_counter()
    model.learn(args.total_timesteps, callback=callbacks, progress_bar=True)
    minutes = (time.perf_counter() - start) / 60
    save_model(model, output / "model.zip")  # atomically: a kill never leaves a torn model

    summary = evaluate_bimanual(model, gym.make(args.env_id, **env_kwargs), args.eval_episodes, seed=10_000)
    finite = {key: None if isinstance(value, float) and math.isnan(value) else value for key, value in summary.items()}
    report = {"env": args.env_id, **env_kwargs, "timesteps": args.total_timesteps, "minutes": round(minutes, 1),
              **finite, "arguments": dataclasses.asdict(args), "system": system_info()}  # fmt: skip
    atomic_write_text(output / "metrics.json", json.dumps(report, indent=2))
    print(f"trained {args.total_timesteps} steps in {minutes:.1f} min; model: {output / 'model.zip'}")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
