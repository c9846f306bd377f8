"""Env steps per second of every bimanual_gym task beside its physics limit and gymnasium-robotics' single-arm Fetch.

    python benchmarks/env_speed.py [--steps 1000] [--n-objects 3]

``--n-objects`` applies to the tasks with a variable number of objects; the others have their fixed regions.

Prints one JSON object. The physics limit is ``1 / (n_substeps x raw mj_step time)`` of the same model; all numbers
come from one run, so compare the ratios, not the absolute speeds (shared machines are noisy).
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import gymnasium_robotics
import mujoco

import bimanual_gym
from bimanual_gym.registration import OBJECT_COUNT_IDS


def env_steps_per_second(env: gym.Env, steps: int, seed: int = 0) -> float:
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def physics_limit(model: mujoco.MjModel, data: mujoco.MjData, n_substeps: int, steps: int) -> float:
    data = mujoco.MjData(model) if data is None else data
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start) / n_substeps


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--n-objects", type=int, default=3)
    args = parser.parse_args()
    gym.register_envs(gymnasium_robotics)
    results = {}
    for env_id in bimanual_gym.ENV_IDS:
        kwargs = {"n_objects": args.n_objects} if env_id in OBJECT_COUNT_IDS else {}
        env = gym.make(env_id, **kwargs)
        speed = env_steps_per_second(env, args.steps)
        inner = env.unwrapped
        limit = physics_limit(inner.model, inner.data, inner.scene.n_substeps, 20 * args.steps)
        results[env_id] = {"steps_per_s": round(speed, 1), "physics_limit_steps_per_s": round(limit, 1),
                           "fraction_of_physics_limit": round(speed / limit, 3)}  # fmt: skip
    fetch = gym.make("FetchPickAndPlace-v4")
    speed = env_steps_per_second(fetch, args.steps)
    inner = fetch.unwrapped
    limit = physics_limit(inner.model, inner.data, inner.n_substeps, 20 * args.steps)
    results["FetchPickAndPlace-v4"] = {"steps_per_s": round(speed, 1), "physics_limit_steps_per_s": round(limit, 1),
                                       "fraction_of_physics_limit": round(speed / limit, 3)}  # fmt: skip
    reference = results["FetchPickAndPlace-v4"]["steps_per_s"]
    for entry in results.values():
        entry["speed_vs_FetchPickAndPlace"] = round(entry["steps_per_s"] / reference, 3)
    speed = {env_id: entry["steps_per_s"] for env_id, entry in results.items()}
    ratios = {
        "point_vs_fetch_rearrange": round(speed["BimanualPointRearrange-v0"] / speed["BimanualRearrange-v0"], 2),
        "point_vs_fetch_push_door": round(speed["BimanualPointPushDoor-v0"] / speed["BimanualPushDoor-v0"], 2),
    }
    print(json.dumps({"n_objects": args.n_objects, "steps": args.steps, "envs": results, "ratios": ratios}, indent=2))


if __name__ == "__main__":
    main()
