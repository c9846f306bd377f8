"""A picture of the task suite: each task's scene after a reset, rendered offscreen and tiled with its ID.

``python -m bimanual_gym.demo --montage docs/images/tasks.png`` draws it (headless Linux renders through EGL, which
``import bimanual_gym`` selects when there is no display). Pillow, which matplotlib and imageio install (the
``render`` extra), tiles and labels the frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
import numpy as np

#: colour of the label strips and of the tiles a last row leaves empty
BACKGROUND = (255, 255, 255)
LABEL_HEIGHT = 18


def render_scene(env_id: str, width: int, height: int, seed: int = 0) -> np.ndarray:
    """The ``(height, width, 3)`` frame of ``env_id``'s scene after ``reset(seed=seed)``, goals drawn as markers."""
    env = gym.make(env_id, render_mode="rgb_array", width=width, height=height)
    try:
        env.reset(seed=seed)
        return np.asarray(env.render())
    finally:
        env.close()


def tile(frames: Sequence[np.ndarray], labels: Sequence[str], columns: int) -> np.ndarray:
    """The frames (all of one size) in rows of ``columns``, each with its label in a strip above it."""
    from PIL import Image, ImageDraw

    height, width = frames[0].shape[:2]
    rows = -(-len(frames) // columns)
    cell_height = height + LABEL_HEIGHT
    canvas = Image.new("RGB", (columns * width, rows * cell_height), BACKGROUND)
    draw = ImageDraw.Draw(canvas)
    for k, (frame, label) in enumerate(zip(frames, labels, strict=True)):
        x, y = (k % columns) * width, (k // columns) * cell_height
        draw.text((x + 4, y + 3), label, fill=(0, 0, 0))
        canvas.paste(Image.fromarray(frame), (x, y + LABEL_HEIGHT))
    return np.asarray(canvas)


def save_montage(path: str | Path, env_ids: Sequence[str], width: int = 240, height: int = 180,
                 columns: int = 4, seed: int = 0) -> Path:  # fmt: skip
    """Render every task of ``env_ids`` and write the tiled picture as a PNG.

    :param path: PNG file to write (its folder is created)
    :param env_ids: the tasks, in reading order
    :param width: width of one task's frame, pixels
    :param height: height of one task's frame, pixels
    :param columns: tiles per row
    :param seed: reset seed of every task (objects, goals and start poses)
    :return: ``path``
    """
    from PIL import Image

    frames = [render_scene(env_id, width, height, seed) for env_id in env_ids]
    picture = Image.fromarray(tile(frames, [env_id.removesuffix("-v0") for env_id in env_ids], columns))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A 256-colour palette keeps a committed picture of rendered scenes small (a third of the RGB file's size).
    picture.quantize(256).save(path, optimize=True)
    return path
