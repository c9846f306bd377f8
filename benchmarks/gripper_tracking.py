"""How fast a Fetch gripper follows its actions: travel per step at full action, and its lag behind the mocap.

    python benchmarks/gripper_tracking.py [--weld-timeconst S ...] [--output gripper_tracking.json]

On ``BimanualRearrange-v0``, for each weld time constant (``penetration.set_weld_timeconst``; the env's own is
0.02 s): robot 0's grip-site travel over 6 steps of a full action (5 cm commanded per step) along +x, +y and -z from
a fixed reset, and the mean distance between each gripper and its mocap target after 300 random steps. A softer
weld bounds contact forces less tightly but slows every gripper; this measures the second half of that trade.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from json_report import print_and_write
from penetration import set_weld_timeconst

import bimanual_gym  # noqa: F401  (registers the envs)

AXES = {"+x": (0, 1.0), "+y": (1, 1.0), "-z": (2, -1.0)}


def measure(weld_timeconst: float | None, seed: int = 0, random_steps: int = 300) -> dict:
    env = gym.make("BimanualRearrange-v0").unwrapped
    if weld_timeconst is not None:
        set_weld_timeconst(env.model, weld_timeconst)
    robots = env.scene.robots
    travel = {}
    for name, (axis, sign) in AXES.items():
        env.reset(seed=seed)
        action = np.zeros(env.action_space.shape)
        action[axis] = sign  # robot 0's first action component is its x displacement
        moved = []
        for _ in range(6):
            before = robots[0].end_effector_position()
            env.step(action)
            moved.append(sign * float(robots[0].end_effector_position()[axis] - before[axis]))
        travel[name] = [round(100 * m, 2) for m in moved]
    env.reset(seed=seed + 1)
    rng = np.random.default_rng(seed)
    lags = []
    for _ in range(random_steps):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
        lags += [np.linalg.norm(r.data.xpos[r.gripper_body] - r.data.mocap_pos[r.mocap_id]) for r in robots]
    env.close()
    return {"travel_cm_per_step": travel, "mean_lag_cm": round(100 * float(np.mean(lags)), 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weld-timeconst", type=float, nargs="+", default=[0.02, 0.03, 0.04], help="seconds")
    parser.add_argument("--output", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    if not all(t > 0 for t in args.weld_timeconst):
        parser.error(f"--weld-timeconst values must be > 0 seconds, got {args.weld_timeconst}")
    report = {"env": "BimanualRearrange-v0", "results": {str(t): measure(t) for t in args.weld_timeconst}}
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
