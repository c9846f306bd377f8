"""Score a trained model with the paper's criteria (success, domination, conflict, finish steps).

python examples/train_dair.py && python examples/evaluate.py outputs/dair_point_rearrange/model.zip
Same as: python -m sb3_dair evaluate MODEL --env BimanualPointRearrange-v0 \\
    --env-kwargs n_objects=1 steps_per_object=30 \\
    "scene_kwargs={'object_radius': 0.12, 'gripper_init_size': 0.1, 'gripper_init_offset': 0.12}"
"""

import sys

import gymnasium as gym
import torch

import bimanual_gym  # noqa: F401  (registers the envs)
from bimanual_gym.metrics import summarize
from sb3_dair import CPU_ENV_ID, cpu_env_kwargs
from sb3_dair.evaluation import evaluate_episodes, load_model

torch.set_num_threads(1)
path = sys.argv[1] if len(sys.argv) > 1 else "outputs/dair_point_rearrange/model.zip"
env = gym.make(CPU_ENV_ID, **cpu_env_kwargs())  # the task examples/train_dair.py trains on
model, algo, transferred = load_model(path, env)  # any SB3 / DAIR / MADDPG zip; DAIR transfers to other n_objects
summary = summarize(evaluate_episodes(model, env, n_episodes=20, progress_bar=True))
for key in ("success_rate", "domination_rate", "conflict_rate", "contact_rate", "finish_steps"):
    print(f"{key:16s} {summary[key]:.3f} +- {summary[f'{key}_std']:.3f}")
print(f"untouched episodes: {summary['untouched_episodes']} of {summary['episodes']}")
