"""A short training run of ``paper_preset()`` (512-d, batch 512, 40 updates per two episodes) on the CPU-sized
``BimanualPointRearrange-v0`` with one env (SB3 counts a schedule in episodes with one env only): its speed and
the success it reaches, as JSON. Part of
``benchmarks/gpu_check.sh``; on a CPU it runs too, at a few updates per second.

    python benchmarks/paper_preset_run.py --device cuda --steps 20000 --output paper_preset_20k.json
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
from json_report import print_and_write
from stable_baselines3.common.env_util import make_vec_env

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import CPU_ENV_ID, SAC, DairPolicy, cpu_env_kwargs, paper_preset
from sb3_dair.evaluation import evaluate_bimanual


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20_000, help="env steps (over all envs)")
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--compile", choices=("true", "false"), default="true", help="SAC(compile=...)")
    parser.add_argument("--episodes", type=int, default=20, help="deterministic evaluation episodes afterwards")
    parser.add_argument("--output", help="also write the JSON report to this file")
    args = parser.parse_args()
    if args.steps < 1 or args.episodes < 1:
        parser.error("--steps and --episodes must be >= 1")

    env = make_vec_env(CPU_ENV_ID, n_envs=1, seed=0, env_kwargs=cpu_env_kwargs())
    compile = args.compile == "true"
    model = SAC(DairPolicy, env, seed=0, device=args.device, compile=compile, learning_starts=1_000, **paper_preset())
    start = time.perf_counter()
    model.learn(args.steps)
    seconds = time.perf_counter() - start
    eval_env = gym.make(CPU_ENV_ID, **cpu_env_kwargs())
    summary = evaluate_bimanual(model, eval_env, n_episodes=args.episodes, seed=100_000)
    report = {
        "env_id": CPU_ENV_ID,
        "env_steps": args.steps,
        "n_envs": 1,
        "device": args.device,
        "compile": compile,
        "seconds": round(seconds, 1),
        "env_steps_per_s": round(args.steps / seconds, 1),
        "gradient_steps": model._n_updates,
        "evaluation_episodes": args.episodes,
        "success_rate": summary["success_rate"],
    }
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
