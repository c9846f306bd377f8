"""Attention heatmaps of a trained DAIR model, as the paper's Figure 6: one step, and the whole episode.

python examples/train_dair.py && python examples/attention_heatmap.py outputs/dair_point_rearrange/model.zip
Same as: python -m sb3_dair heatmap MODEL --env BimanualPointRearrange-v0 \\
    --env-kwargs n_objects=1 steps_per_object=30 \\
    "scene_kwargs={'object_radius': 0.12, 'gripper_init_size': 0.1, 'gripper_init_offset': 0.12}" --step 20 \\
    --output attention_step20.png
"""

import sys

import gymnasium as gym
import torch

import bimanual_gym  # noqa: F401  (registers the envs)
from sb3_dair import CPU_ENV_ID, cpu_env_kwargs
from sb3_dair.evaluation import load_model, run_episode
from sb3_dair.plots import plot_attention_episode, plot_attention_step

torch.set_num_threads(1)
path = sys.argv[1] if len(sys.argv) > 1 else "outputs/dair_point_rearrange/model.zip"
env = gym.make(CPU_ENV_ID, **cpu_env_kwargs())  # the task examples/train_dair.py trains on
model, _, _ = load_model(path, env)
episode = run_episode(model, env, seed=0, attention=True)  # episode.attention: (T, N robots, N + M entities)
plot_attention_step(episode.attention[20], "attention_step20.png", title="step 20")
plot_attention_episode(episode.attention, "attention_episode.png")
print("wrote attention_step20.png and attention_episode.png")
