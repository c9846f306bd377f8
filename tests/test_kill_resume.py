"""A curriculum stage killed with SIGKILL at several points (between checkpoints, in the middle of writing one) and
resumed each time ends with every transition, log row and counter of an uninterrupted run's bookkeeping."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = "BimanualPointRearrange-v0"
BUDGET, SAVE_FREQ, LEARNING_STARTS, GRADIENT_STEPS = 600, 100, 100, 2

#: the child: one curriculum stage; KILL_AT_REPLACE=k kills the process (SIGKILL) just before the k-th rename of a
#: checkpoint zip, i.e. with the checkpoint's replay buffer written and its model zip only a temporary file
CHILD = f"""
import json, os, signal, sys
import sb3_dair.tools.files as files
from sb3_dair.curriculum import Curriculum, Stage, run_curriculum

kill_at, renames = int(os.environ.get("KILL_AT_REPLACE", "0")), [0]
real_replace = os.replace

def replace(source, target):
    if str(target).endswith("_steps.zip"):
        renames[0] += 1
        if renames[0] == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
    real_replace(source, target)

files.os.replace = replace

def on_stage_start(number, model):
    record = dict(num_timesteps=model.num_timesteps, episodes=model._episode_num, updates=model._n_updates,
                  transitions=model.replay_buffer.size(), success_window=len(model.ep_success_buffer or ()))
    with open("starts.jsonl", "a") as file:
        file.write(json.dumps(record) + "\\n")

curriculum = Curriculum(stages=(Stage(n_objects=1, n_timesteps={BUDGET}),), eval_episodes=1)
hyperparams = dict(n_envs=1, learning_starts={LEARNING_STARTS}, batch_size=32, policy_kwargs=dict(embed_dim=8),
                   gradient_steps={GRADIENT_STEPS})
run_curriculum("dair", "{ENV}", "{ROOT / "zoo_configs" / "dair_cpu.yml"}", curriculum, "logs", seed=0, verbose=0,
               save_freq={SAVE_FREQ}, hyperparams=hyperparams, on_stage_start=on_stage_start)
"""


def start(folder: Path, kill_at_replace: int = 0) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    env["KILL_AT_REPLACE"] = str(kill_at_replace)
    return subprocess.Popen(
        [sys.executable, "-c", CHILD], cwd=folder, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def progress_rows(stage: Path) -> list[dict]:
    with open(stage / "progress.csv") as file:
        return list(csv.DictReader(file))


@pytest.mark.slow
def test_sigkill_at_several_points_loses_nothing(tmp_path):
    stage = tmp_path / "logs" / "dair" / f"{ENV}_1"
    kept_rows: list[list[dict]] = []

    def snapshot():  # the rows a resume from the newest complete checkpoint must keep
        steps = max(int(path.name.split("_")[2]) for path in stage.glob("rl_model_*_steps.zip"))
        kept_rows.append([row for row in progress_rows(stage) if float(row["time/total_timesteps"]) <= steps])

    # 1. killed from outside between checkpoints, once two checkpoints exist
    child = start(tmp_path)
    while len(list(stage.glob("rl_model_*_steps.zip"))) < 2:
        assert child.poll() is None, child.communicate()[1][-3000:]
        time.sleep(0.05)
    time.sleep(0.5)
    child.send_signal(signal.SIGKILL)
    child.wait()
    snapshot()
    # 2. killed in the middle of writing a checkpoint (buffer renamed, zip not yet), twice in a row
    for _ in range(2):
        child = start(tmp_path, kill_at_replace=2)
        child.wait(timeout=600)
        assert child.returncode == -signal.SIGKILL, child.stderr.read()[-3000:]
        assert list(stage.glob(".rl_model_*.tmp.zip"))  # the kill left the zip as a temporary file, not a checkpoint
        snapshot()
    # 3. runs to the end
    child = start(tmp_path)
    _, err = child.communicate(timeout=600)
    assert child.returncode == 0, err[-3000:]
    assert list(stage.glob(".*.tmp*")) == []  # the resume removed the interrupted writes

    starts = [json.loads(line) for line in (tmp_path / "starts.jsonl").read_text().splitlines()]
    assert starts[0]["num_timesteps"] == 0 and len(starts) == 4
    for resumed in starts[1:]:
        steps = resumed["num_timesteps"]
        assert steps > 0 and steps % SAVE_FREQ == 0
        assert resumed["transitions"] == steps  # every transition up to the checkpoint
        assert resumed["updates"] == GRADIENT_STEPS * (steps - LEARNING_STARTS)  # every gradient step counted once
        assert resumed["success_window"] == resumed["episodes"] > 0  # episode statistics refilled from monitor.csv
    metrics = json.loads((stage / "metrics.json").read_text())
    assert metrics["num_timesteps"] == BUDGET

    rows = progress_rows(stage)
    steps = [float(row["time/total_timesteps"]) for row in rows]
    assert steps == sorted(set(steps)) and steps[-1] <= BUDGET  # each logged once, in order
    for kept in kept_rows:
        assert rows[: len(kept)] == kept  # nothing logged before a checkpoint is lost
    with open(stage / "0.monitor.csv") as file:
        episodes = list(csv.DictReader(line for line in file if not line.startswith("#")))
    from sb3_dair.tools.model_zip import ModelFile

    assert (
        len(episodes) == ModelFile.open(stage / f"{ENV}.zip").raw["_episode_num"]
    )  # one monitor row per counted episode
