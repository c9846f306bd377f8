"""Env steps per second of every bimanual_gym task beside its physics limit and gymnasium-robotics' single-arm Fetch.

    python benchmarks/env_speed.py [--steps 1000] [--n-objects 3]

``--n-objects`` applies to the tasks with a variable number of objects; the others have their fixed regions.

Prints one JSON object. The physics limit is ``1 / (n_substeps x raw mj_step time)`` of the same model, measured on a
copy of the env's MuJoCo data from the states the env visits; env and physics timings alternate in short chunks
(resets included on the env side, as in training). Both are timed in this process's CPU time, so other processes on
a shared machine do not count (the speeds are those of one unloaded core, about); what they still change (caches,
frequency) hits env and physics alike. Compare the ratios, not the absolute speeds.
"""

from __future__ import annotations

import argparse
import copy
import time

import gymnasium as gym
import gymnasium_robotics
import mujoco
from json_report import print_and_write

import bimanual_gym
from bimanual_gym.registration import OBJECT_COUNT_IDS


def speeds(env: gym.Env, n_substeps: int, steps: int, chunk: int = 25, seed: int = 0) -> tuple[float, float]:
    """``(env steps per second, physics limit in env steps per second)``, measured in alternating chunks."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    inner = env.unwrapped
    env_time = physics_time = 0.0
    for _ in range(steps // chunk):
        actions = [env.action_space.sample() for _ in range(chunk)]
        start = time.process_time()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        env_time += time.process_time() - start
        physics = copy.copy(inner.data)  # the state the env reached, stepped without the env
        start = time.process_time()
        for _ in range(chunk * n_substeps):
            mujoco.mj_step(inner.model, physics)
        physics_time += time.process_time() - start
    done = steps // chunk * chunk
    return done / env_time, done / physics_time


def entry(speed: float, limit: float) -> dict[str, float]:
    return {"steps_per_s": round(speed, 1), "physics_limit_steps_per_s": round(limit, 1),
            "fraction_of_physics_limit": round(speed / limit, 3)}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--n-objects", type=int, default=3)
    parser.add_argument("--output", help="also write the JSON report to this file")
    args = parser.parse_args()
    gym.register_envs(gymnasium_robotics)
    results = {}
    for env_id in bimanual_gym.ENV_IDS:
        kwargs = {"n_objects": args.n_objects} if env_id in OBJECT_COUNT_IDS else {}
        env = gym.make(env_id, **kwargs)
        results[env_id] = entry(*speeds(env, env.unwrapped.scene.n_substeps, args.steps))
    fetch = gym.make("FetchPickAndPlace-v4")
    results["FetchPickAndPlace-v4"] = entry(*speeds(fetch, fetch.unwrapped.n_substeps, args.steps))
    reference = results["FetchPickAndPlace-v4"]["steps_per_s"]
    for result in results.values():
        result["speed_vs_FetchPickAndPlace"] = round(result["steps_per_s"] / reference, 3)
    speed = {env_id: result["steps_per_s"] for env_id, result in results.items()}
    ratios = {
        "point_vs_fetch_rearrange": round(speed["BimanualPointRearrange-v0"] / speed["BimanualRearrange-v0"], 2),
        "point_vs_fetch_push_door": round(speed["BimanualPointPushDoor-v0"] / speed["BimanualPushDoor-v0"], 2),
    }
    print_and_write({"n_objects": args.n_objects, "steps": args.steps, "envs": results, "ratios": ratios}, args.output)


if __name__ == "__main__":
    main()
