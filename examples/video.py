"""Video of a trained model's rollout (offscreen MuJoCo rendering) with the attention bars drawn on every frame.

python examples/train_dair.py && python examples/video.py dair_point_rearrange.zip
Same as: python -m sb3_dair video MODEL --env BimanualPointRearrange-v0 --env-kwargs n_objects=1 --attention \\
    --output rollout.mp4
"""

import sys

import gymnasium as gym
import torch

import bimanual_gym  # noqa: F401  (registers the envs; sets MUJOCO_GL=egl on headless Linux)
from sb3_dair.evaluation import load_model, run_episode
from sb3_dair.plots import overlay_attention, write_video

torch.set_num_threads(1)
path = sys.argv[1] if len(sys.argv) > 1 else "dair_point_rearrange.zip"
env = gym.make("BimanualPointRearrange-v0", n_objects=1, render_mode="rgb_array", width=320, height=240)
model, _, _ = load_model(path, env)
episode = run_episode(model, env, seed=0, attention=True, render=True)
frames = overlay_attention(episode.frames, episode.attention)  # attention bars on every frame
write_video(frames, "rollout.mp4", fps=25)  # or "rollout.gif"
env.close()  # frees the offscreen GL context before exit
print(f"wrote rollout.mp4 ({len(frames)} frames)")
