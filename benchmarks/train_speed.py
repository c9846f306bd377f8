"""Gradient steps per second of DAIR, Attention (dair_coef=0) and stock SB3 SAC+MLP on the same env, as JSON.

Every model gets a HER replay buffer filled with the same number of random transitions, then ``model.train()`` is
timed alone (no env stepping), the methods interleaved over ``--repeats`` rounds (the best round is reported, the
machine being shared). FLOPs per update are the matmul FLOPs counted by ``torch.utils.flop_counter`` over one update
(forward and backward of every network, elementwise ops not counted); GFLOP/s = FLOPs/update x updates/s.

    python benchmarks/train_speed.py                       # 2 discs, DAIR encoders 128-d, batch 256 and 512
    python benchmarks/train_speed.py --embed-dim 512 --steps 10   # the paper's width
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import gymnasium as gym
import numpy as np
import stable_baselines3 as sb3
import torch as th
from stable_baselines3 import HerReplayBuffer
from torch.utils.flop_counter import FlopCounterMode

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import SAC, DairPolicy


def build(method: str, env: gym.Env, batch_size: int, args: argparse.Namespace):
    common = dict(
        batch_size=batch_size,
        learning_starts=0,
        buffer_size=100_000,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
        seed=0,
        device=args.device,
    )
    optimizer_kwargs = dict(fused=True) if args.fused else {}
    if method == "sac_mlp":
        policy_kwargs = dict(net_arch=[args.mlp_width] * 3, optimizer_kwargs=optimizer_kwargs)
        return sb3.SAC("MultiInputPolicy", env, policy_kwargs=policy_kwargs, **common)
    policy_kwargs = dict(embed_dim=args.embed_dim, optimizer_kwargs=optimizer_kwargs)
    dair_coef = 0.05 if method == "dair" else 0.0
    return SAC(DairPolicy, env, dair_coef=dair_coef, policy_kwargs=policy_kwargs, **common)


def fill(model, n_transitions: int) -> None:
    model.learning_starts = n_transitions
    model.learn(n_transitions)  # random actions until learning_starts: no gradient step is taken


def count_flops(model, batch_size: int, warmup: int) -> int:
    model.train(warmup, batch_size)
    with FlopCounterMode(display=False) as counter:
        model.train(1, batch_size)
    return counter.get_total_flops()


def time_steps(model, batch_size: int, steps: int) -> float:
    start = time.perf_counter()
    model.train(steps, batch_size)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BimanualPointRearrange-v0")
    parser.add_argument("--n-objects", type=int, default=2)
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[256, 512])
    parser.add_argument("--embed-dim", type=int, default=128, help="DAIR encoder width (paper: 512)")
    parser.add_argument("--mlp-width", type=int, default=256, help="SAC+MLP width (3 hidden layers)")
    parser.add_argument("--steps", type=int, default=30, help="timed gradient steps per configuration")
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved timing rounds; the best round is reported")
    parser.add_argument("--transitions", type=int, default=2_000, help="random transitions in the buffer")
    parser.add_argument("--threads", type=int, default=th.get_num_threads())
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--no-fused", dest="fused", action="store_false", help="plain (not fused) Adam")
    args = parser.parse_args()
    th.set_num_threads(args.threads)

    env = gym.make(args.env, n_objects=args.n_objects)
    results: dict[str, dict[str, dict[str, float]]] = {}
    for batch_size in args.batch_sizes:
        methods = ("dair", "attention", "sac_mlp")
        models = {method: build(method, env, batch_size, args) for method in methods}
        flops = {}
        for method, model in models.items():
            fill(model, args.transitions)
            flops[method] = count_flops(model, batch_size, args.warmup)
        # Interleave the methods over several rounds so that load from other processes hits them alike.
        rates: dict[str, list[float]] = {method: [] for method in methods}
        for _ in range(args.repeats):
            for method, model in models.items():
                rates[method].append(time_steps(model, batch_size, args.steps))
        row = {}
        for method in methods:
            best = max(rates[method])
            row[method] = {
                "steps_per_s": round(best, 2),
                "steps_per_s_rounds": [round(r, 2) for r in rates[method]],
                "flops_per_update": flops[method],
                "gflops_per_s": round(flops[method] * best / 1e9, 2),
            }
        row["ratios"] = {
            "dair_over_attention_time": round(row["attention"]["steps_per_s"] / row["dair"]["steps_per_s"], 3),
            "dair_over_sac_mlp_time": round(row["sac_mlp"]["steps_per_s"] / row["dair"]["steps_per_s"], 3),
            "dair_over_sac_mlp_flops": round(row["dair"]["flops_per_update"] / row["sac_mlp"]["flops_per_update"], 3),
        }
        results[f"batch_{batch_size}"] = row
    report = {
        "env": args.env,
        "n_objects": args.n_objects,
        "embed_dim": args.embed_dim,
        "mlp_arch": [args.mlp_width] * 3,
        "fused_adam": args.fused,
        "threads": args.threads,
        "device": args.device,
        "torch": th.__version__,
        "cpu": platform.processor() or platform.machine(),
        "results": results,
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
