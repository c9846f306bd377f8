"""Video of a trained model's rollout (offscreen MuJoCo rendering) with the attention bars drawn on every frame.

python examples/train_dair.py && python examples/video.py outputs/dair_point_rearrange/model.zip
Same as: python -m sb3_dair video MODEL --env BimanualPointRearrange-v0 \\
    --env-kwargs n_objects=1 steps_per_object=30 \\
    "scene_kwargs={'object_radius': 0.12, 'gripper_init_size': 0.1, 'gripper_init_offset': 0.12}" --attention \\
    --output rollout.mp4
"""

import sys

import gymnasium as gym
import torch

import bimanual_gym  # noqa: F401  (registers the envs; sets MUJOCO_GL=egl on headless Linux)
from sb3_dair import CPU_ENV_ID, cpu_env_kwargs
from sb3_dair.evaluation import load_model, run_episode
from sb3_dair.plots import overlay_attention, write_video

torch.set_num_threads(1)
path = sys.argv[1] if len(sys.argv) > 1 else "outputs/dair_point_rearrange/model.zip"
env = gym.make(CPU_ENV_ID, **cpu_env_kwargs(), render_mode="rgb_array", width=320, height=240)
model, _, _ = load_model(path, env)
episode = run_episode(model, env, seed=0, attention=True, render=True)
frames = overlay_attention(episode.frames, episode.attention)  # attention bars on every frame
write_video(frames, "rollout.mp4", fps=25)  # or "rollout.gif"
env.close()  # frees the offscreen GL context before exit
print(f"wrote rollout.mp4 ({len(frames)} frames)")
