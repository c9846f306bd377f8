"""Curriculum over the number of objects: weights carried across stages, per-stage outputs, resuming."""

import json
from pathlib import Path

import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_dair.curriculum import Curriculum, Stage, latest_checkpoint, load_curriculum, run_curriculum

ROOT = Path(__file__).resolve().parents[1]
ENV = "BimanualPointRearrange-v0"
CONF = str(ROOT / "zoo_configs" / "dair_cpu.yml")
TINY = dict(n_envs=1, learning_starts=100, batch_size=32, policy_kwargs=dict(embed_dim=8))
CURRICULUM = Curriculum(
    stages=(Stage(n_objects=1, n_timesteps=300), Stage(n_objects=2, n_timesteps=300)), eval_episodes=2
)


class InterruptAt(BaseCallback):
    """Raises KeyboardInterrupt (like Ctrl-C) in stage ``stage`` once ``steps`` samples are done."""

    def __init__(self, stage: list[int], steps: int):
        super().__init__()
        self.stage, self.steps = stage, steps

    def _on_step(self) -> bool:
        if self.stage[0] == 2 and self.num_timesteps >= self.steps:
            raise KeyboardInterrupt
        return True


def run(tmp_path, **kwargs):
    return run_curriculum("dair", ENV, CONF, CURRICULUM, tmp_path, seed=0, verbose=0, hyperparams=TINY, **kwargs)


def test_two_stages_carry_weights_and_resume(tmp_path):
    current_stage, carried = [0], {}

    def on_stage_start(number, model):
        current_stage[0] = number
        carried[number] = {key: value.clone() for key, value in model.policy.state_dict().items()}

    with pytest.raises(KeyboardInterrupt):
        run(tmp_path, save_freq=100, on_stage_start=on_stage_start, callbacks=[InterruptAt(current_stage, 250)])
    root = tmp_path / "dair"
    stage1, stage2 = root / f"{ENV}_1", root / f"{ENV}_2"
    metrics1 = json.loads((stage1 / "metrics.json").read_text())
    assert metrics1["n_objects"] == 1 and metrics1["num_timesteps"] == 300
    assert {"success_rate", "domination_rate", "conflict_rate"} <= set(metrics1["evaluation"])
    assert (stage1 / "progress.csv").is_file() and (stage1 / ENV / "config.yml").is_file()

    # stage 2 started from stage 1's final weights (the networks do not depend on the number of objects)
    trained = load_from_zip_file(stage1 / f"{ENV}.zip", device="cpu")[1]["policy"]
    assert carried[2].keys() == trained.keys()
    assert all(th.equal(carried[2][key], trained[key]) for key in trained)
    assert not (stage2 / "metrics.json").exists()
    checkpoint = latest_checkpoint(stage2)
    assert checkpoint is not None and checkpoint[1] >= 250
    assert (stage2 / f"rl_model_replay_buffer_{checkpoint[1]}_steps.pkl").is_file()
    logged = (stage2 / "progress.csv").read_text().splitlines()
    monitor = (stage2 / "0.monitor.csv").read_text().splitlines()
    (stage2 / "rl_model_999_steps.zip").write_bytes(b"")  # a torn newest checkpoint (as a kill mid-write leaves)

    # run again: stage 1 is skipped, stage 2 continues from its checkpoint with the remaining budget
    stage1_mtime = (stage1 / f"{ENV}.zip").stat().st_mtime
    current_stage[0] = 0
    resumed = {}
    buffers = {}

    def on_resume(number, model):
        resumed.setdefault(number, model.num_timesteps)
        buffers[number] = model.replay_buffer.size()

    results = run(tmp_path, on_stage_start=on_resume)
    assert list(resumed) == [2] and resumed[2] == checkpoint[1]
    # the transitions before the checkpoint are back (the buffer is larger than the budget); a Ctrl-C checkpoint is
    # written in the middle of a step, before SB3 stores that step's transition
    assert buffers[2] == checkpoint[1] - 1
    assert (stage2 / "progress.csv").read_text().splitlines()[: len(logged)] == logged  # earlier rows kept
    assert (stage2 / "0.monitor.csv").read_text().splitlines()[: len(monitor)] == monitor
    assert (stage1 / f"{ENV}.zip").stat().st_mtime == stage1_mtime
    assert [result["num_timesteps"] for result in results] == [300, 300]
    assert json.loads((root / "curriculum.json").read_text())["completed"] == [1, 2]
    data = load_from_zip_file(stage2 / f"{ENV}.zip", device="cpu")[0]
    assert data["observation_space"]["regions"].shape[0] == 2 and data["num_timesteps"] == 300


def test_load_curriculum_and_errors(tmp_path):
    curriculum = load_curriculum(ROOT / "zoo_configs" / "curriculum_cpu.yml", ENV)
    assert [stage.n_objects for stage in curriculum.stages] == [1, 2, 3]
    assert curriculum.stages[0].success_threshold == 0.9
    path = tmp_path / "bad.yml"
    path.write_text(f"{ENV}:\n  stages:\n    - {{n_object: 1, n_timesteps: 10}}\n")
    with pytest.raises(ValueError, match="n_object"):
        load_curriculum(path, ENV)
    with pytest.raises(ValueError, match="no curriculum"):
        load_curriculum(path, "BimanualRearrange-v0")
    with pytest.raises(ValueError):
        Stage(n_objects=0, n_timesteps=10)
    for bad, match in [
        ('{n_objects: "2", n_timesteps: 10}', "n_objects must be a whole number"),
        ("{n_objects: 1, n_timesteps: 10, success_threshold: 2}", "success_threshold"),
    ]:
        path.write_text(f"{ENV}:\n  stages:\n    - {bad}\n")
        with pytest.raises(ValueError, match=match):
            load_curriculum(path, ENV)
    path.write_text(f"{ENV}:\n  eval_episodes: 0\n  stages:\n    - {{n_objects: 1, n_timesteps: 10}}\n")
    with pytest.raises(ValueError, match="eval_episodes must be a whole number >= 1"):
        load_curriculum(path, ENV)


def test_finished_stage_is_never_retrained(tmp_path):
    """A stage whose final model exists but whose evaluation did not finish is evaluated again, not retrained."""
    single = Curriculum(stages=(Stage(n_objects=1, n_timesteps=150),), eval_episodes=1)
    run_curriculum("dair", ENV, CONF, single, tmp_path, seed=0, verbose=0, hyperparams=TINY)
    stage = tmp_path / "dair" / f"{ENV}_1"
    (stage / "metrics.json").unlink()
    model_bytes = (stage / f"{ENV}.zip").read_bytes()
    started = []
    results = run_curriculum(
        "dair", ENV, CONF, single, tmp_path, seed=0, verbose=0, hyperparams=TINY,
        on_stage_start=lambda number, model: started.append(number),
    )  # fmt: skip
    assert started == [] and (stage / f"{ENV}.zip").read_bytes() == model_bytes
    assert results[0]["num_timesteps"] == 150 and (stage / "metrics.json").is_file()
