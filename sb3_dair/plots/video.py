"""Rollout videos (mp4 through imageio-ffmpeg, or gif) with the robots' attention drawn as bars onto every frame."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

#: bar colours of the entities (matplotlib's tab10), robots first then regions, cycling
ENTITY_COLORS = np.array(
    [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194)],
    dtype=np.uint8,
)

VIDEO_SUFFIXES = (".mp4", ".gif")


def draw_attention_bars(frame: np.ndarray, attention: np.ndarray) -> np.ndarray:
    """A copy of ``frame`` (H, W, 3) with a panel in its bottom-left corner: one row per robot (robot 0 on top), one bar
    per entity (colours of :data:`ENTITY_COLORS`, robots then regions) whose height is the attention ``alpha[i, j]``.

    :param frame: an RGB ``uint8`` image
    :param attention: ``(N, N + M)`` attention of the step shown
    """
    frame = np.array(frame, dtype=np.uint8, copy=True)
    attention = np.clip(np.asarray(attention, dtype=float), 0.0, 1.0)
    height, width = frame.shape[:2]
    n_robots, n_entities = attention.shape
    row_height = max(4, height // (4 * n_robots))
    bar_width = max(2, width // (3 * n_entities))
    panel = frame[height - n_robots * row_height :, : n_entities * bar_width]
    panel //= 3  # darken the background so the bars read on any scene
    for i in range(n_robots):
        bottom = (i + 1) * row_height
        for j in range(n_entities):
            bar = round(attention[i, j] * (row_height - 1))
            if bar > 0:
                panel[bottom - bar : bottom, j * bar_width : (j + 1) * bar_width - 1] = ENTITY_COLORS[
                    j % len(ENTITY_COLORS)
                ]
    return frame


def overlay_attention(frames: Sequence[np.ndarray], attention: np.ndarray) -> list[np.ndarray]:
    """Frames of an episode (``T + 1``: reset, then each step) with the attention bars of the step that led to each
    frame drawn on it (frame ``k + 1`` shows the result of the action chosen with ``attention[k]``)."""
    if len(frames) != len(attention) + 1:
        raise ValueError(
            f"expected {len(attention) + 1} frames for {len(attention)} attention steps, got {len(frames)}"
        )
    return [frames[0]] + [draw_attention_bars(f, a) for f, a in zip(frames[1:], attention, strict=True)]


def write_video(frames: Sequence[np.ndarray], path: str | os.PathLike, fps: int = 25) -> Path:
    """Write RGB frames to ``path``: ``.mp4`` (H.264 through imageio-ffmpeg) or ``.gif`` (looping).

    :param frames: equally sized ``(H, W, 3)`` ``uint8`` images
    :param path: output file, its suffix picks the format
    :param fps: frames per second
    """
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"video file must end with one of {VIDEO_SUFFIXES}, got {path.name!r}")
    if len(frames) == 0:
        raise ValueError("no frames to write")
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, list(frames), duration=1000.0 / fps, loop=0)
    else:
        with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=16) as writer:
            for frame in frames:
                writer.append_data(np.asarray(frame, dtype=np.uint8))
    return path
