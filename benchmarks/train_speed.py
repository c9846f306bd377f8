"""Gradient-step speed of DAIR, Attention (dair_coef=0), MADDPG and stock SB3 SAC+MLP on the same env, as JSON.

Every model gets a HER replay buffer filled with the same random transitions, then ``model.train()`` is timed alone
(no env stepping; HER sampling included), the methods interleaved over ``--repeats`` rounds and the best round
reported (the machine is shared). FLOPs per step are the matmul FLOPs counted by ``torch.utils.flop_counter`` over one
step (forward and backward of every network; elementwise ops not counted). GFLOP/s = FLOPs/step x steps/s, and
``efficiency_vs_sac_mlp`` is a method's GFLOP/s over SAC+MLP's in the same run (the issue's target: >= 1).
``fraction_of_peak`` divides by the fp32 matmul peak measured in the same run (best of a few 1024^3 matmuls).

    python benchmarks/train_speed.py                                  # CPU preset: 64-d, batch 256, 1 and 2 discs
    python benchmarks/train_speed.py --num-threads 1 2 --n-objects 1 2    # the issue's grid
    python benchmarks/train_speed.py --embed-dim 512 --batch-size 512 --steps 10 --methods dair   # paper width
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import stable_baselines3 as sb3
import torch as th
from json_report import print_and_write
from stable_baselines3 import HerReplayBuffer
from torch.utils.flop_counter import FlopCounterMode

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import MADDPG, SAC, DairPolicy, cpu_env_kwargs

METHODS = ("dair", "attention", "maddpg", "sac_mlp")


def build(method: str, env: gym.Env, args: argparse.Namespace) -> Any:
    common: dict[str, Any] = dict(
        batch_size=args.batch_size,
        learning_starts=0,
        buffer_size=100_000,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
        seed=0,
        device=args.device,
    )
    optimizer_kwargs = dict(fused=True)
    if method == "sac_mlp":
        policy_kwargs = dict(net_arch=[args.mlp_width] * 3, optimizer_kwargs=optimizer_kwargs)
        return sb3.SAC("MultiInputPolicy", env, policy_kwargs=policy_kwargs, **common)
    if method == "maddpg":
        policy_kwargs = dict(net_arch=[args.mlp_width] * 2, optimizer_kwargs=optimizer_kwargs)
        return MADDPG("MultiInputPolicy", env, policy_kwargs=policy_kwargs, **common)
    policy_kwargs: dict[str, Any] = dict(embed_dim=args.embed_dim, optimizer_kwargs=optimizer_kwargs)
    if args.compile_attention:
        policy_kwargs["compile_attention"] = True
    dair_coef = 0.05 if method == "dair" else 0.0
    return SAC(DairPolicy, env, dair_coef=dair_coef, policy_kwargs=policy_kwargs, **common)


def fill(model: Any, n_transitions: int) -> None:
    model.learning_starts = n_transitions
    model.learn(n_transitions)  # random actions until learning_starts: no gradient step is taken


def count_flops(model: Any, batch_size: int, warmup: int) -> int:
    model.train(warmup, batch_size)
    with FlopCounterMode(display=False) as counter:
        model.train(1, batch_size)
    return counter.get_total_flops()


def time_steps(model: Any, batch_size: int, steps: int) -> float:
    """Milliseconds per gradient step."""
    start = time.perf_counter()
    model.train(steps, batch_size)
    return (time.perf_counter() - start) / steps * 1e3


def matmul_peak(size: int = 1024, repeats: int = 10) -> float:
    """Best fp32 GFLOP/s of a ``size``-cubed matmul with the current thread count."""
    a, b = th.randn(size, size), th.randn(size, size)
    a @ b
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - start)
    return 2 * size**3 / best / 1e9


def measure(env_id: str, n_objects: int, threads: int, args: argparse.Namespace) -> dict[str, Any]:
    th.set_num_threads(threads)
    env = gym.make(env_id, **cpu_env_kwargs(n_objects=n_objects))
    models = {method: build(method, env, args) for method in args.methods}
    flops = {}
    for method, model in models.items():
        fill(model, args.transitions)
        flops[method] = count_flops(model, args.batch_size, args.warmup)
    # Interleave the methods over several rounds so that load from other processes hits them alike.
    times: dict[str, list[float]] = {method: [] for method in models}
    peaks = []
    for _ in range(args.repeats):
        peaks.append(matmul_peak())
        for method, model in models.items():
            times[method].append(time_steps(model, args.batch_size, args.steps))
    peak = max(peaks)
    row: dict[str, Any] = {"matmul_peak_gflops_per_s": round(peak, 1)}
    for method in models:
        ms = min(times[method])
        gflops = flops[method] / 1e9
        row[method] = {
            "ms_per_step": round(ms, 2),
            "ms_per_step_rounds": [round(t, 2) for t in times[method]],
            "gflop_per_step": round(gflops, 4),
            "gflops_per_s": round(gflops / ms * 1e3, 1),
            "fraction_of_peak": round(gflops / ms * 1e3 / peak, 3),
        }
    if "sac_mlp" in models:
        mlp_rate = row["sac_mlp"]["gflops_per_s"]
        for method in models:
            row[method]["efficiency_vs_sac_mlp"] = round(row[method]["gflops_per_s"] / mlp_rate, 3)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BimanualPointRearrange-v0", help="env ID (with sb3_dair.cpu_env_kwargs)")
    parser.add_argument("--n-objects", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--num-threads", type=int, nargs="+", default=[1, 2], help="torch thread counts")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--embed-dim", type=int, default=64, help="DAIR encoder width (CPU preset: 64, paper: 512)")
    parser.add_argument("--mlp-width", type=int, default=256, help="SAC+MLP width (3 hidden layers; MADDPG: 2)")
    parser.add_argument("--compile-attention", action="store_true", help="DairPolicy(compile_attention=True)")
    parser.add_argument("--steps", type=int, default=30, help="timed gradient steps per round")
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved timing rounds; the best is reported")
    parser.add_argument("--transitions", type=int, default=2_000, help="random transitions in the buffer")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--output", help="also write the JSON report to this file")
    args = parser.parse_args()
    for name in ("batch_size", "embed_dim", "mlp_width", "steps", "repeats", "transitions"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")

    results = {
        f"{n_objects}_objects/{threads}_threads": measure(args.env, n_objects, threads, args)
        for n_objects in args.n_objects
        for threads in args.num_threads
    }
    report = {
        "env": args.env,
        "batch_size": args.batch_size,
        "embed_dim": args.embed_dim,
        "compile_attention": args.compile_attention,
        "mlp_arch": [args.mlp_width] * 3,
        "device": args.device,
        "results": results,
    }
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
