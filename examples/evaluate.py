"""Score a trained model with the paper's criteria (success, domination, conflict, finish steps).

python examples/train_dair.py && python examples/evaluate.py dair_point_rearrange.zip
Same as: python -m sb3_dair evaluate dair_point_rearrange.zip --env BimanualPointRearrange-v0 --env-kwargs n_objects=1
"""

import sys

import gymnasium as gym
import torch

import bimanual_gym  # noqa: F401  (registers the envs)
from bimanual_gym.metrics import summarize
from sb3_dair.evaluation import evaluate_episodes, load_model

torch.set_num_threads(1)
path = sys.argv[1] if len(sys.argv) > 1 else "dair_point_rearrange.zip"
env = gym.make("BimanualPointRearrange-v0", n_objects=1)
model, algo, transferred = load_model(path, env)  # any SB3 / DAIR / MADDPG zip; DAIR transfers to other n_objects
summary = summarize(evaluate_episodes(model, env, n_episodes=20, progress_bar=True))
for key in ("success_rate", "domination_rate", "conflict_rate", "contact_rate", "finish_steps"):
    print(f"{key:16s} {summary[key]:.3f} +- {summary[f'{key}_std']:.3f}")
print(f"untouched episodes: {summary['untouched_episodes']} of {summary['episodes']}")
