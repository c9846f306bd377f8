"""Scripted rollouts of a task: a picture of the scene and the paper's metrics.

python -m bimanual_gym.demo --env BimanualRearrange-v0 --n-objects 2 --episodes 5 --image outputs/scene.png
python -m bimanual_gym.demo --montage docs/images/tasks.png     # every task's scene in one picture, no rollouts
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import bimanual_gym
from bimanual_gym.metrics import episode_metrics, summarize
from bimanual_gym.registration import OBJECT_COUNT_IDS
from bimanual_gym.scripted import make_controller


def run(env_id: str, n_objects: int, episodes: int, seed: int, image: Path | None) -> dict:
    kwargs = {"n_objects": n_objects} if env_id in OBJECT_COUNT_IDS else {}
    env = gym.make(env_id, render_mode="rgb_array" if image else None, **kwargs)
    results = []
    for episode in tqdm(range(episodes), desc=f"{env_id} scripted"):
        observation, _ = env.reset(seed=seed + episode)
        controller = make_controller(env.unwrapped, observation)
        infos, truncated = [], False
        while not truncated:
            observation, _, _, truncated, info = env.step(controller(observation))
            infos.append(info)
        results.append(episode_metrics(infos))
        if image is not None and episode == 0:
            import imageio.v3 as iio

            image.parent.mkdir(parents=True, exist_ok=True)
            iio.imwrite(image, env.render())
    env.close()
    return summarize(results)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="BimanualRearrange-v0", choices=bimanual_gym.ENV_IDS)
    parser.add_argument("--n-objects", type=int, default=2, help="for the tasks with a variable number of objects")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--image", type=Path, default=None, help="PNG of the final scene of the first episode")
    parser.add_argument("--montage", type=Path, default=None,
                        help="instead of rollouts: a PNG of every task's scene after a reset")  # fmt: skip
    parser.add_argument("--tile-size", type=int, nargs=2, default=(240, 180), metavar=("WIDTH", "HEIGHT"),
                        help="size of one task's frame in the montage, pixels")  # fmt: skip
    args = parser.parse_args(argv)
    if args.montage is not None:
        from bimanual_gym.montage import save_montage

        width, height = args.tile_size
        print(save_montage(args.montage, bimanual_gym.ENV_IDS, width, height, seed=args.seed))
        return
    summary = run(args.env, args.n_objects, args.episodes, args.seed, args.image)
    header = {"env": args.env} | ({"n_objects": args.n_objects} if args.env in OBJECT_COUNT_IDS else {})
    print(json.dumps(header | {key: _round(value) for key, value in summary.items()}))


def _round(value):
    """JSON-safe: NaN (a criterion no episode defines) becomes null."""
    if isinstance(value, float):
        return round(value, 4) if np.isfinite(value) else None
    return value


if __name__ == "__main__":
    main()
