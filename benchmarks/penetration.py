"""Worst contact penetration of every bimanual_gym task over random-action rollouts.

    python benchmarks/penetration.py [--steps 2000] [--seed 0] [--env-ids ID ...] [--weld-timeconst S]
                                     [--output penetration.json]

Every physics substep is inspected (through MuJoCo's control callback, which runs after collision detection), so a
penetration that lasts a single substep is seen. Penetration is ``max(0, -dist)`` of MuJoCo's active contacts, i.e.
how far two geoms overlap; contacts within their margin but apart count as 0. Episodes are reset when truncated.

Prints (and optionally writes) one JSON object: per task the worst penetration in mm, the geom pair and the step
where it happened, and the 99.9th percentile over substeps. ``--weld-timeconst`` replaces the time constant of the
Fetch mocap welds (Fetch's 0.02 s) after the env is built, to measure a softer weld (docs/reliability.md); the envs
themselves are unchanged.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
from json_report import print_and_write

import bimanual_gym
from bimanual_gym.diagnostics import warning_counts


class PenetrationProbe:
    """Records, at every substep, the deepest overlap among the active contacts of one model."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.depths: list[float] = []
        self.worst = (0.0, "", -1)
        self.step = 0

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if model is not self.model or data.ncon == 0:
            self.depths.append(0.0)
            return
        dist = data.contact.dist[: data.ncon]
        index = int(np.argmin(dist))
        depth = max(0.0, -float(dist[index]))
        self.depths.append(depth)
        if depth > self.worst[0]:
            g1, g2 = data.contact.geom[index]
            names = f"{model.geom(g1).name or model.body(model.geom_bodyid[g1]).name} / " + (
                model.geom(g2).name or model.body(model.geom_bodyid[g2]).name
            )
            self.worst = (depth, names, self.step)


def set_weld_timeconst(model: mujoco.MjModel, timeconst: float) -> None:
    """Give every weld of ``model`` (the Fetch grippers' mocap welds) the ``solref`` time constant ``timeconst``."""
    welds = model.eq_type == mujoco.mjtEq.mjEQ_WELD
    model.eq_solref[welds, 0] = timeconst


def measure(env_id: str, steps: int, seed: int, weld_timeconst: float | None = None) -> dict:
    env = gym.make(env_id).unwrapped
    if weld_timeconst is not None:
        set_weld_timeconst(env.model, weld_timeconst)
    probe = PenetrationProbe(env.model)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    warnings: Counter[str] = Counter()
    mujoco.set_mjcb_control(probe)
    try:
        for step in range(steps):
            probe.step = step
            _, _, _, truncated, _ = env.step(env.action_space.sample())
            if truncated:
                warnings.update(warning_counts(env.data))
                mujoco.set_mjcb_control(None)  # resets settle the robots: not part of the rollout
                env.reset()
                mujoco.set_mjcb_control(probe)
    finally:
        mujoco.set_mjcb_control(None)
    warnings.update(warning_counts(env.data))
    depths = np.array(probe.depths)
    depth, pair, at_step = probe.worst
    return {
        "worst_mm": round(1000 * depth, 2),
        "worst_pair": pair,
        "worst_step": at_step,
        "p99_9_mm": round(1000 * float(np.quantile(depths, 0.999)), 2),
        "substeps": len(depths),
        "mujoco_warnings": warnings,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="random env steps per task")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-ids", nargs="+", default=bimanual_gym.ENV_IDS, choices=bimanual_gym.ENV_IDS)
    parser.add_argument("--weld-timeconst", type=float, help="seconds; default: the envs' own welds (0.02)")
    parser.add_argument("--output", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    if args.weld_timeconst is not None and not args.weld_timeconst > 0:
        parser.error(f"--weld-timeconst must be > 0 seconds, got {args.weld_timeconst}")
    results = {env_id: measure(env_id, args.steps, args.seed, args.weld_timeconst) for env_id in args.env_ids}
    report = {"steps": args.steps, "seed": args.seed, "weld_timeconst": args.weld_timeconst, "tasks": results}
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
