"""Gradient-step speed of DAIR, Attention (dair_coef=0), per-agent SAC+MLP, MADDPG and stock SB3 SAC+MLP, eager and
compiled (``SAC(compile=True)``), as JSON.

Every model gets a HER replay buffer filled with the same random transitions, then ``model.train()`` is timed alone
(no env stepping; HER sampling, optimiser steps and the target update included). The models of one setting are
timed interleaved, round after round (``--repeats``), so that load from other processes hits them alike; each
method's best round is reported, and ``speedup`` is the compiled twin's step rate over the eager one's: per round
(``speedup_rounds``, eager and compiled measured back to back) and of the best rounds. ``compile_seconds`` is the
first ``train`` call of the compiled model, cold (the script starts with an empty inductor cache) and warm (a new
process reading the cache the cold compile wrote). FLOPs per step are the matmul FLOPs counted by
``torch.utils.flop_counter`` over one eager step; ``fraction_of_peak`` divides the eager rate by the best fp32
1024^3 matmul of the same run.

    python benchmarks/train_speed.py                                       # CPU preset: 1 and 2 threads, 2 discs
    python benchmarks/train_speed.py --num-threads 1 --repeats 12 --output benchmarks/results/train_speed.json
    python benchmarks/train_speed.py --embed-dim 512 --batch-size 512 --steps 10 --methods dair sac_mlp   # paper width
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

if __name__ == "__main__" and "--warm-compile-only" not in sys.argv:
    # Before torch is imported: a fresh inductor cache folder makes the first compile cold. The warm-compile
    # subprocess inherits the folder, filled by then.
    os.environ["TORCHINDUCTOR_CACHE_DIR"] = tempfile.mkdtemp(prefix="train_speed_inductor_")

import gymnasium as gym
import stable_baselines3 as sb3
import torch as th
from json_report import print_and_write
from stable_baselines3 import HerReplayBuffer
from torch.utils.flop_counter import FlopCounterMode

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import MADDPG, SAC, DairPolicy, PerAgentMlpPolicy, cpu_env_kwargs

METHODS = ("dair", "attention", "per_agent_sac", "maddpg", "sac_mlp")
#: the methods trained by sb3_dair.SAC, which have the compiled step
COMPILABLE = ("dair", "attention", "per_agent_sac")


def build(method: str, env: gym.Env, args: argparse.Namespace, compile: bool = False) -> Any:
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
    if method == "per_agent_sac":
        policy_kwargs = dict(net_arch=[args.mlp_width] * 2, optimizer_kwargs=optimizer_kwargs)
        return SAC(PerAgentMlpPolicy, env, policy_kwargs=policy_kwargs, compile=compile, **common)
    policy_kwargs = dict(embed_dim=args.embed_dim, optimizer_kwargs=optimizer_kwargs)
    dair_coef = 0.05 if method == "dair" else 0.0
    return SAC(DairPolicy, env, dair_coef=dair_coef, policy_kwargs=policy_kwargs, compile=compile, **common)


def fill(model: Any, n_transitions: int) -> None:
    model.learning_starts = n_transitions
    model.learn(n_transitions)  # random actions until learning_starts: no gradient step is taken


def count_flops(model: Any, batch_size: int) -> int:
    with FlopCounterMode(display=False) as counter:
        model.train(1, batch_size)
    return counter.get_total_flops()


def time_steps(model: Any, batch_size: int, steps: int) -> float:
    """Milliseconds per gradient step."""
    start = time.perf_counter()
    model.train(steps, batch_size)
    return (time.perf_counter() - start) / steps * 1e3


def first_call_seconds(model: Any, batch_size: int) -> float:
    start = time.perf_counter()
    model.train(1, batch_size)
    return time.perf_counter() - start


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


def warm_compile_seconds(method: str, n_objects: int, threads: int, args: argparse.Namespace) -> float:
    """The first compiled ``train`` call in a new process that reads this process's (now filled) inductor cache."""
    command = [sys.executable, __file__, "--warm-compile-only", method, "--n-objects", str(n_objects),
               "--num-threads", str(threads), "--env", args.env, "--batch-size", str(args.batch_size),
               "--embed-dim", str(args.embed_dim), "--mlp-width", str(args.mlp_width),
               "--transitions", str(args.transitions), "--device", args.device]  # fmt: skip
    output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    return float(output.strip().splitlines()[-1])


def measure(n_objects: int, threads: int, args: argparse.Namespace) -> dict[str, Any]:
    th.set_num_threads(threads)
    env = gym.make(args.env, **cpu_env_kwargs(n_objects=n_objects))
    models = {method: build(method, env, args) for method in args.methods}
    if not args.no_compile:
        models.update({f"{m}_compiled": build(m, env, args, compile=True) for m in args.methods if m in COMPILABLE})
    flops, compile_seconds = {}, {}
    for name, model in models.items():
        fill(model, args.transitions)
        if name.endswith("_compiled"):
            method = name.removesuffix("_compiled")
            compile_seconds[method] = {"cold": round(first_call_seconds(model, args.batch_size), 1)}
            if not args.no_warm_compile:
                warm = warm_compile_seconds(method, n_objects, threads, args)
                compile_seconds[method]["warm"] = round(warm, 1)
        else:
            flops[name] = count_flops(model, args.batch_size)
        model.train(args.warmup, args.batch_size)
    times: dict[str, list[float]] = {name: [] for name in models}
    peaks = []
    for _ in range(args.repeats):
        peaks.append(matmul_peak())
        for name, model in models.items():
            times[name].append(time_steps(model, args.batch_size, args.steps))
    peak = max(peaks)
    row: dict[str, Any] = {"matmul_peak_gflops_per_s": round(peak, 1)}
    for method in args.methods:
        ms = min(times[method])
        gflops = flops[method] / 1e9
        entry: dict[str, Any] = {
            "ms_per_step": round(ms, 2),
            "ms_per_step_rounds": [round(t, 2) for t in times[method]],
            "gflop_per_step": round(gflops, 4),
            "gflops_per_s": round(gflops / ms * 1e3, 1),
            "fraction_of_peak": round(gflops / ms * 1e3 / peak, 3),
        }
        compiled = times.get(f"{method}_compiled")
        if compiled is not None:
            rounds = [eager / fast for eager, fast in zip(times[method], compiled, strict=True)]
            entry["compiled"] = {
                "ms_per_step": round(min(compiled), 2),
                "ms_per_step_rounds": [round(t, 2) for t in compiled],
                "speedup": round(ms / min(compiled), 3),
                "speedup_rounds": [round(r, 3) for r in rounds],
                "speedup_median_round": round(sorted(rounds)[len(rounds) // 2], 3),
                "compile_seconds": compile_seconds[method],
            }
        row[method] = entry
    return row


def warm_compile_only(args: argparse.Namespace) -> None:
    th.set_num_threads(args.num_threads[0])
    env = gym.make(args.env, **cpu_env_kwargs(n_objects=args.n_objects[0]))
    model = build(args.warm_compile_only, env, args, compile=True)
    fill(model, args.transitions)
    print(first_call_seconds(model, args.batch_size))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BimanualPointRearrange-v0", help="env ID (with sb3_dair.cpu_env_kwargs)")
    parser.add_argument("--n-objects", type=int, nargs="+", default=[2])
    parser.add_argument("--num-threads", type=int, nargs="+", default=[1, 2], help="torch thread counts")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--embed-dim", type=int, default=64, help="DAIR encoder width (CPU preset: 64, paper: 512)")
    parser.add_argument("--mlp-width", type=int, default=256, help="MLP width (SAC+MLP: 3 layers; others: 2)")
    parser.add_argument("--no-compile", action="store_true", help="time the eager steps only")
    parser.add_argument("--no-warm-compile", action="store_true", help="skip the warm-compile subprocess")
    parser.add_argument("--steps", type=int, default=30, help="timed gradient steps per round")
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=5, help="interleaved timing rounds; the best is reported")
    parser.add_argument("--transitions", type=int, default=2_000, help="random transitions in the buffer")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--warm-compile-only", choices=COMPILABLE, help=argparse.SUPPRESS)
    parser.add_argument("--output", help="also write the JSON report to this file")
    args = parser.parse_args()
    for name in ("batch_size", "embed_dim", "mlp_width", "steps", "repeats", "transitions"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.warm_compile_only:
        warm_compile_only(args)
        return

    results = {
        f"{n_objects}_objects/{threads}_threads": measure(n_objects, threads, args)
        for n_objects in args.n_objects
        for threads in args.num_threads
    }
    report = {
        "env": args.env,
        "batch_size": args.batch_size,
        "embed_dim": args.embed_dim,
        "mlp_arch": [args.mlp_width] * 3,
        "device": args.device,
        "steps_per_round": args.steps,
        "repeats": args.repeats,
        "results": results,
    }
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
