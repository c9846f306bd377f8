"""``python -m bimanual_gym.demo --montage`` draws the README's picture of the tasks: every task's scene, one tile
each, none of them blank."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import bimanual_gym
from bimanual_gym.montage import LABEL_HEIGHT

ROOT = Path(__file__).resolve().parents[1]
WIDTH, HEIGHT, COLUMNS = 64, 48, 4  # small frames: the picture's layout, not its resolution, is under test


def test_montage_command_draws_every_task(tmp_path):
    path = tmp_path / "tasks.png"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    command = [sys.executable, "-m", "bimanual_gym.demo", "--montage", str(path), "--tile-size", str(WIDTH),
               str(HEIGHT)]  # fmt: skip
    result = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    picture = np.asarray(Image.open(path).convert("RGB"))
    rows = -(-len(bimanual_gym.ENV_IDS) // COLUMNS)
    assert picture.shape == (rows * (HEIGHT + LABEL_HEIGHT), COLUMNS * WIDTH, 3)
    for k, env_id in enumerate(bimanual_gym.ENV_IDS):
        top, left = (k // COLUMNS) * (HEIGHT + LABEL_HEIGHT), (k % COLUMNS) * WIDTH
        label = picture[top : top + LABEL_HEIGHT, left : left + WIDTH]
        frame = picture[top + LABEL_HEIGHT : top + LABEL_HEIGHT + HEIGHT, left : left + WIDTH]
        assert frame.std() > 10, f"{env_id}: its tile is blank"  # a rendered scene has robots, table and floor
        assert (label < 128).any(), f"{env_id}: its tile has no label"


def test_committed_montage_is_small():
    """The README's picture is committed: a palette PNG of a few tens of kB, not a photograph's megabytes."""
    path = ROOT / "docs" / "images" / "tasks.png"
    assert path.stat().st_size < 100_000
    assert Image.open(path).mode == "P"
