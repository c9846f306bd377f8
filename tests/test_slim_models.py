"""Slim (policy-only) model files: what a user gets from ``save_model(..., slim=True)``, the study runner and
``python -m sb3_dair slim``: a file a tenth of the size that every inference tool takes, that acts like the full
one, and that nothing trains further."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import ENV, ENV_ARGS

from sb3_dair import SAC
from sb3_dair.cli import main
from sb3_dair.dair.presets import cpu_preset
from sb3_dair.dair.transfer import transfer
from sb3_dair.evaluation import load_model
from sb3_dair.generalization import generalization_table
from sb3_dair.tools.model_zip import ModelFile, SlimModelError
from sb3_dair.tools.slim_model import SlimConversionError, save_model, slim_content, verify_slim


def tiny_env(n_objects: int = 1) -> gym.Env:
    return gym.make(ENV, n_objects=n_objects, max_episode_steps=8)


def slim_copy(full: Path, folder: Path) -> Path:
    """``save_model(..., slim=True)`` of the model in ``full``."""
    model, _, _ = load_model(full, tiny_env())
    return save_model(model, folder / f"slim_{full.stem}", slim=True)


@pytest.mark.parametrize("algo", ["dair", "sac", "maddpg"])
def test_a_slim_file_acts_like_its_full_file(tiny_models, tmp_path, algo):
    env = tiny_env()
    slim = slim_copy(tiny_models[algo], tmp_path)
    assert slim.suffix == ".zip" and ModelFile.open(slim).kind == "slim"
    assert ModelFile.open(tiny_models[algo]).kind == "full"
    with zipfile.ZipFile(slim) as archive:
        assert not [name for name in archive.namelist() if "optimizer" in name or name == "pytorch_variables.pth"]
    full_model, full_algo, _ = load_model(tiny_models[algo], env)
    slim_model, slim_algo, _ = load_model(slim, env)
    assert slim_algo == full_algo
    assert ModelFile.open(slim).task == ModelFile.open(tiny_models[algo]).task  # the task check still works
    assert slim_model.num_timesteps == full_model.num_timesteps == 30
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        assert np.array_equal(
            full_model.predict(observation, deterministic=True)[0],
            slim_model.predict(observation, deterministic=True)[0],
        )


def test_a_slim_cpu_preset_dair_file_is_a_tenth_of_the_full_one(tmp_path):
    """The CPU preset's DAIR on two discs after a few updates (Adam has moments then): the full zip's 2.77 MB
    (policy, optimiser states), the slim one's 0.24 MB (the actor)."""
    env = gym.make("BimanualPointRearrange-v0", n_objects=2, max_episode_steps=8)
    settings = {**cpu_preset(compile=False), "learning_starts": 32, "batch_size": 16, "buffer_size": 100}
    model = SAC("DairPolicy", env, **settings, device="cpu", seed=0)
    model.learn(40)
    full, slim = save_model(model, tmp_path / "full.zip"), save_model(model, tmp_path / "slim.zip", slim=True)
    full_size, slim_size = full.stat().st_size, slim.stat().st_size
    assert 2_600_000 < full_size < 2_900_000 and 200_000 < slim_size < 280_000
    actor = sum(tensor.numel() * tensor.element_size() for tensor in model.policy.actor.state_dict().values())
    assert slim_size < actor + 40_000  # the actor's weights and the readable data, nothing else


def test_every_inference_tool_takes_a_slim_file(tiny_models, tmp_path):
    slim = str(slim_copy(tiny_models["dair"], tmp_path))
    output = tmp_path / "evaluation.json"
    assert main(["evaluate", slim, *ENV_ARGS, "--episodes", "2", "--output", str(output), "--no-progress"]) == 0
    assert json.loads(output.read_text())["models"][0]["episodes"] == 2
    two = ["--env", ENV, "--env-kwargs", "n_objects=2", "max_episode_steps=8"]  # the transfer to another count
    assert main(["evaluate", slim, *two, "--episodes", "1", "--no-progress"]) == 0
    assert main(["heatmap", slim, *ENV_ARGS, "--output", str(tmp_path / "heatmap.png")]) == 0
    assert main(["attention", slim, *ENV_ARGS, "--episodes", "1", "--output", str(tmp_path / "attention.csv")]) == 0
    video = tmp_path / "video.gif"
    assert (
        main(["video", slim, *ENV_ARGS, "--attention", "--output", str(video), "--width", "64", "--height", "48"]) == 0
    )
    assert video.stat().st_size > 0 and (tmp_path / "heatmap.png").stat().st_size > 0
    moved = transfer(slim, tiny_env(2), device="cpu")
    assert tiny_env(2).action_space.contains(moved.predict(tiny_env(2).reset(seed=0)[0], deterministic=True)[0])
    manifest = {"env": ENV, "env_kwargs": {"max_episode_steps": 8}, "episodes": 1, "settings": ["1->1", "1->2"],
                "methods": {"DAIR": {"models": {1: [slim]}}}}  # fmt: skip
    rows = generalization_table(manifest)
    assert [row["seeds"] for row in rows] == [1, 1] and all(row["success_mean"] is not None for row in rows)


def test_nothing_trains_a_slim_file_further(tiny_models, tmp_path):
    import argparse

    from sb3_dair.zoo.experiment import ZooExperimentManager

    slim = slim_copy(tiny_models["dair"], tmp_path)
    with pytest.raises(SlimModelError, match=rf"{slim}.*slim \(policy-only\).*full model.save\(\)"):
        SAC.load(slim, env=tiny_env())
    loaded, _, _ = load_model(slim, tiny_env())
    with pytest.raises(SlimModelError, match=rf"slim \(policy-only\) model file \({slim}\)"):
        loaded.learn(10)
    with pytest.raises(SlimModelError, match="cannot be trained further"):
        transfer(slim, tiny_env(2), device="cpu").learn(10)  # a curriculum stage from a slim file
    config = Path(__file__).resolve().parents[1] / "zoo_configs" / "dair_cpu.yml"
    manager = ZooExperimentManager(
        argparse.Namespace(), "dair", ENV, str(tmp_path / "logs"), trained_agent=str(slim), config=str(config),
        device="cpu",
    )  # fmt: skip
    with pytest.raises(SlimModelError, match=rf"{slim} is a slim.*continue training \(-i / --trained-agent\)"):
        manager.setup_experiment()


def test_the_slim_command_converts_in_place_once_verified(tiny_models, tmp_path, capsys):
    copies = [shutil.copy(tiny_models[algo], tmp_path / f"{algo}.zip") for algo in ("dair", "maddpg")]
    before = [
        load_model(path, tiny_env())[0].predict(tiny_env().reset(seed=3)[0], deterministic=True)[0] for path in copies
    ]
    assert main(["slim", *map(str, copies)]) == 0
    assert "2 file(s) slim" in capsys.readouterr().out
    for path, action in zip(copies, before, strict=True):
        assert ModelFile.open(path).slim and path.stat().st_size < 0.6 * tiny_models["dair"].stat().st_size
        assert np.array_equal(
            load_model(path, tiny_env())[0].predict(tiny_env().reset(seed=3)[0], deterministic=True)[0], action
        )
    assert main(["slim", str(copies[0])]) == 0 and "already slim" in capsys.readouterr().out


def test_the_slim_command_refuses_a_file_it_cannot_verify_and_leaves_it_untouched(tiny_models, tmp_path, capsys):
    # a full file whose weights miss one actor tensor: its slim copy could not act as the data says
    tampered = tmp_path / "tampered.zip"
    with zipfile.ZipFile(tiny_models["dair"]) as source, zipfile.ZipFile(tampered, "w") as target:
        for name in source.namelist():
            content = source.read(name)
            if name == "policy.pth":
                weights = th.load(io.BytesIO(content), weights_only=True)
                weights.pop(next(key for key in weights if key.startswith("actor.")))
                buffer = io.BytesIO()
                th.save(weights, buffer)
                content = buffer.getvalue()
            target.writestr(name, content)
    original = tampered.read_bytes()
    assert main(["slim", str(tampered)]) == 2
    error = capsys.readouterr().err
    assert f"{tampered}: the slim copy differs from the full file" in error and "left unchanged" in error
    assert tampered.read_bytes() == original


def test_a_slim_copy_with_one_weight_changed_is_refused(tiny_models):
    full = ModelFile.open(tiny_models["dair"])
    slim = ModelFile.from_bytes(slim_content(full), full.path)
    verify_slim(full, slim)  # the honest copy passes
    with zipfile.ZipFile(io.BytesIO(slim.content)) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    weights = th.load(io.BytesIO(members["policy.pth"]), weights_only=True)
    key = next(iter(weights))
    weights[key].view(-1)[0] = th.nextafter(weights[key].view(-1)[0], th.tensor(np.inf))  # one float, one ulp
    buffer = io.BytesIO()
    th.save(weights, buffer)
    members["policy.pth"] = buffer.getvalue()
    tampered = io.BytesIO()
    with zipfile.ZipFile(tampered, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)
    with pytest.raises(SlimConversionError, match=rf"tensor {key} is not byte-equal"):
        verify_slim(full, ModelFile.from_bytes(tampered.getvalue(), full.path))


@pytest.mark.parametrize("machine", ["same", "new"])
def test_a_study_run_resumed_at_a_stage_end_needs_no_stage_zip(tmp_path, machine):
    """The runner's ``model.zip`` and ``stage<k>.zip`` are slim; a run stopped right after its first stage starts the
    next from its checkpoint (``checkpoint/``, or ``resume.ckpt`` on a new machine), never from a committed zip: on the
    same machine it finishes as if it had never stopped."""
    from test_warm_resume import interrupted_run, study

    from sb3_dair.study import execute_run

    run, folder = interrupted_run(tmp_path / "stopped", after=100)  # stage 1 is 100 steps: stopped as stage 2 began
    assert ModelFile.open(folder / "stage1.zip").slim
    (folder / "stage1.zip").unlink()  # not read back
    if machine == "new":
        shutil.rmtree(folder / "checkpoint")
    resumed = execute_run(run, tmp_path / "stopped", verbose=0)
    assert resumed["num_timesteps"] == 300 and ModelFile.open(folder / "model.zip").slim
    if machine == "new":
        (warm,) = resumed["warm_resumes"]
        assert warm["step"] == 100 and "stage 1 had finished" in warm["reason"]
        return
    whole = execute_run(study().runs()[0], tmp_path / "whole", verbose=0)
    assert resumed["final"] == whole["final"] and resumed["transfer"] == whole["transfer"]
    curves = [[{k: v for k, v in p.items() if k != "train_seconds"} for p in r["curve"]] for r in (resumed, whole)]
    assert curves[0] == curves[1]
