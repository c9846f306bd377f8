"""The committed models converted to slim files (``python -m sb3_dair slim``) still evaluate to the figures their
``result.json`` records: exactly where this machine is the recording one (the same CPU model and instruction set:
float results need not agree across CPUs, docs/results.md), otherwise within :data:`TOLERANCE`."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import pytest

from sb3_dair.common.provenance import system_info
from sb3_dair.evaluation import evaluate_bimanual, load_model
from sb3_dair.study.run import clean
from sb3_dair.study.validation import load_study
from sb3_dair.tools.model_zip import ModelFile

ROOT = Path(__file__).resolve().parents[1]
#: on another CPU a borderline contact step (of thousands) can flip: conflict and domination move by < 0.001
TOLERANCE = dict(abs=1e-3, rel=1e-3)
#: (study, run key): a Fetch run and a two-disc point-mass run recorded on an AVX2 AMD EPYC (this machine's kind), both
#: with a transfer evaluation, and a point-mass run recorded on an AVX-512 one; 50 episodes each (the recorded
#: protocol), about a minute in all
CONVERTED_RUNS = [
    ("fetch_stretch", "fetch_rearrange_1block/dair/seed0"),
    ("cpu_repro_extra_seeds", "rearrange_2disc/dair/seed3"),
    ("search_door_demonstrations", "push_door/dair/seed0"),
]


def same_machine(recorded: dict) -> bool:
    current = system_info()
    return all(recorded.get(key) == current.get(key) for key in ("cpu", "cpu_capability"))


def assert_figures(measured: dict, recorded: dict, exact: bool, where: str) -> None:
    for key, value in recorded.items():
        if exact or value is None or isinstance(value, int):
            assert measured[key] == value, f"{where}: {key} {measured[key]} != {value}"
        else:
            assert measured[key] == pytest.approx(value, **TOLERANCE), f"{where}: {key}"


@pytest.mark.parametrize(("name", "key"), CONVERTED_RUNS, ids=[f"{name}/{key}" for name, key in CONVERTED_RUNS])
def test_a_converted_model_evaluates_to_its_recorded_figures(name, key):
    study = load_study(ROOT / "studies" / f"{name}.yaml")
    run = next(run for run in study.runs() if run.key == key)
    folder = run.directory(ROOT / "results" / name)
    assert ModelFile.open(folder / "model.zip").slim
    result = json.loads((folder / "result.json").read_text())
    protocol = result["evaluation_protocol"]
    kwargs = dict(n_episodes=protocol["episodes"], seed=protocol["seed"], deterministic=protocol["deterministic"])
    exact = same_machine(result["system"])
    recorded = {None: result["final"], **{int(count): figures for count, figures in result["transfer"].items()}}
    for n_objects, figures in recorded.items():
        env_id, env_kwargs = run.task.env(n_objects)
        env = gym.make(env_id, **env_kwargs)
        model, _, _ = load_model(folder / "model.zip", env)
        measured = clean(evaluate_bimanual(model, env, **kwargs))
        env.close()
        assert_figures(measured, figures, exact, f"{name}/{key}, {n_objects or 'final'} objects")
