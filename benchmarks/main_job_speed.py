"""The README's main job (``examples/train_dair.py``) at two commits, old and new, one after the other on the same
machine, as JSON: wall time, env steps per second of training and the success the job prints.

Each commit is checked out into a temporary ``git worktree`` and its job runs there as a subprocess with
``PYTHONPATH`` set to that worktree, so the code of the commit is what runs, under the same installed libraries.
``--order`` alternates which commit goes first when ``--repeats`` > 1, so that a drift in the machine's load hits
both alike; ``ratio`` is old wall time over new (above 1: the new commit is faster). Measure on a machine with
nothing else running: the jobs take two threads each by default.

    python benchmarks/main_job_speed.py --old 6f01a26 --new HEAD --output benchmarks/results/main_job_speed.json
    python benchmarks/main_job_speed.py --old 6f01a26 --new HEAD --total-timesteps 4000   # a quick check
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from json_report import print_and_write

REPO = Path(__file__).resolve().parent.parent


def commit_of(revision: str) -> str:
    return subprocess.run(["git", "-C", str(REPO), "rev-parse", revision], check=True, capture_output=True,
                          text=True).stdout.strip()  # fmt: skip


def run_job(commit: str, job_args: list[str], scratch: Path) -> dict[str, Any]:
    """One main job at ``commit``: wall seconds, the job's own training minutes and its metrics."""
    tree = scratch / f"tree_{commit[:12]}"
    if not tree.exists():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), commit], check=True,
                       capture_output=True)  # fmt: skip
    output = scratch / f"out_{commit[:12]}_{time.monotonic_ns()}"
    command = [sys.executable, "examples/train_dair.py", "--output-dir", str(output), *job_args]
    start = time.perf_counter()
    subprocess.run(command, cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)}, check=True,
                   stdout=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - start
    metrics = json.loads((output / "metrics.json").read_text())
    steps = metrics["timesteps"]
    return {
        "wall_seconds": round(wall, 1),
        "train_minutes": metrics["minutes"],
        "train_steps_per_second": round(steps / (metrics["minutes"] * 60), 1),
        "success_rate": metrics.get("success_rate"),
        "domination_rate": metrics.get("domination_rate"),
        "conflict_rate": metrics.get("conflict_rate"),
        "finish_steps": metrics.get("finish_steps"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--old", required=True, help="the old commit (e.g. the one before a speed change)")
    parser.add_argument("--new", default="HEAD", help="the new commit (default: HEAD)")
    parser.add_argument("--repeats", type=int, default=1, help="jobs per commit, alternating the order")
    parser.add_argument(
        "--total-timesteps", type=int, default=None, help="the job's --total-timesteps (default: its own)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default=None, help="JSON file to write")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    old, new = commit_of(args.old), commit_of(args.new)
    job_args = ["--seed", str(args.seed)]
    if args.total_timesteps is not None:
        job_args += ["--total-timesteps", str(args.total_timesteps)]
    runs: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
    with tempfile.TemporaryDirectory(prefix="main_job_speed_") as folder:
        scratch = Path(folder)
        try:
            for repeat in range(args.repeats):
                order = (("old", old), ("new", new)) if repeat % 2 == 0 else (("new", new), ("old", old))
                for label, commit in order:
                    runs[label].append(run_job(commit, job_args, scratch))
                    print(f"[main_job_speed] {label} {commit[:8]}: {runs[label][-1]}", file=sys.stderr, flush=True)
        finally:  # the temporary worktrees go with their folder
            for tree in scratch.glob("tree_*"):
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False)
    old_wall = min(run["wall_seconds"] for run in runs["old"])
    new_wall = min(run["wall_seconds"] for run in runs["new"])
    report = {
        "job": "examples/train_dair.py " + " ".join(job_args),
        "old": {"commit": old, "runs": runs["old"]},
        "new": {"commit": new, "runs": runs["new"]},
        "ratio": round(old_wall / new_wall, 3),
        "ratio_rounds": [
            round(o["wall_seconds"] / n["wall_seconds"], 3) for o, n in zip(runs["old"], runs["new"], strict=True)
        ],
    }
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
