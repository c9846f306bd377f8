"""No input runs as code: argument values, config strings, model zips, VecNormalize and replay buffer files; models
remember their task; the zoo's ``check`` works on its own."""

import base64
import json
import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import bimanual_gym  # noqa: F401
from sb3_dair import SAC
from sb3_dair.cli import main as cli_main
from sb3_dair.evaluation import NormalizedModel, load_model
from sb3_dair.tools.args import UnsafeValueError, parse_pairs, parse_value
from sb3_dair.tools.run_files import load_vecnormalize

ROOT = Path(__file__).resolve().parents[1]
ENV = "BimanualPointRearrange-v0"
PAYLOAD = "__import__('pathlib').Path('owned.txt').write_text('owned')"
TINY = dict(learning_starts=20, batch_size=8, buffer_size=100, seed=0, device="cpu")


def run(module, *args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    command = [sys.executable, "-m", module, *map(str, args)]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


class Owned:
    """A pickle that writes ``owned.txt`` into the working directory when it is loaded."""

    def __reduce__(self):
        return (eval, (PAYLOAD,))


@pytest.fixture(scope="module")
def dair_zip(tmp_path_factory):
    folder = tmp_path_factory.mktemp("model")
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    model = SAC("DairPolicy", env, policy_kwargs=dict(embed_dim=8, head_dim=8), **TINY)
    model.learn(30)
    model.save(folder / "dair.zip")
    return folder / "dair.zip"


def test_parser_accepts_what_configs_use_and_refuses_code():
    from stable_baselines3 import HerReplayBuffer
    from torch import nn

    assert parse_value("dict(net_arch=[64, 64], activation_fn=nn.ReLU)") == {
        "net_arch": [64, 64],
        "activation_fn": nn.ReLU,
    }
    assert parse_value("HerReplayBuffer") is HerReplayBuffer and parse_value("th.nn.Tanh") is nn.Tanh
    assert (
        parse_value("sparse") == "sparse" and parse_value("-inf") == float("-inf") and parse_value("(1, 2)") == (1, 2)
    )
    assert parse_pairs(["n_objects:2", "reward_type:'dense'"], ":", "-params") == {
        "n_objects": 2,
        "reward_type": "dense",
    }
    for text in (PAYLOAD, "os.system", "lambda: 0", "open('x').read()", "dict(**x)", "nn.Relu", "1 + 1"):
        with pytest.raises(UnsafeValueError, match="-params x"):
            parse_pairs([f"x:{text}"], ":", "-params")
    with pytest.raises(ValueError, match="key:value"):
        parse_pairs(["no_separator"], ":", "-params")


@pytest.mark.parametrize(
    "program",
    [
        ["sb3_dair.cli", "evaluate", "missing.zip", "--env", ENV, "--env-kwargs", f"x={PAYLOAD}"],
        ["sb3_dair.curriculum", "--env", ENV, "--conf-file", "c", "--curriculum", "c", "-params", f"x:{PAYLOAD}"],
        ["sb3_dair.generalization", "manifest.yml", "--env-kwargs", f"x={PAYLOAD}"],
    ],
    ids=["cli", "curriculum", "generalization"],
)
def test_payload_through_every_entry_point_runs_nothing(program, tmp_path, monkeypatch, capsys):
    import importlib

    monkeypatch.chdir(tmp_path)
    (tmp_path / "manifest.yml").write_text(f"env: {ENV}\nmethods: {{}}\n")
    module, *args = program
    assert importlib.import_module(module).main(args) == 2
    error = capsys.readouterr().err
    assert "call not allowed" in error and "nothing is evaluated as code" in error
    assert not (tmp_path / "owned.txt").exists()


def test_payload_through_the_zoo_launcher_runs_nothing(tmp_path, monkeypatch):
    from sb3_dair.zoo.__main__ import main as zoo_main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", list(sys.argv))
    with pytest.raises(UnsafeValueError, match="--env-kwargs x"):  # rl_zoo3's own parser, in front of which we parse
        zoo_main(["train", "--algo", "dair", "--env", ENV, "--env-kwargs", f"x:{PAYLOAD}"])
    result = run("sb3_dair.zoo", "train", "--algo", "dair", "--env", ENV, "-params", f"x:{PAYLOAD}", cwd=tmp_path)
    assert result.returncode != 0 and "call not allowed" in result.stderr
    assert not (tmp_path / "owned.txt").exists()


def test_zoo_config_strings_are_not_evaluated(tmp_path):
    from sb3_dair.zoo.config import check_entry, load_entry

    config = tmp_path / "dair_cpu.yml"
    config.write_text(f'{ENV}:\n  n_timesteps: 10\n  policy: DairPolicy\n  policy_kwargs: "{PAYLOAD}"\n')
    os.chdir(tmp_path)
    with pytest.raises(UnsafeValueError):
        load_entry(config, ENV)
    assert any("call not allowed" in problem for problem in check_entry("dair", ENV, load_raw(config)))
    assert not (tmp_path / "owned.txt").exists()


def load_raw(path):
    import yaml

    return yaml.safe_load(path.read_text())[ENV]


def craft(source: Path, target: Path, key: str = "action_space") -> None:
    """A copy of ``source`` whose ``key`` entry holds a malicious pickle (its readable description kept)."""
    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    data[key][":serialized:"] = base64.b64encode(pickle.dumps(Owned())).decode()
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def test_malicious_zip_runs_nothing_unless_trusted(dair_zip, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    craft(dair_zip, tmp_path / "evil.zip")
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    model, algo, _ = load_model(tmp_path / "evil.zip", env)  # spaces come from the env: the pickle is never read
    assert algo == "dair" and model.action_space == env.action_space
    assert cli_main(["evaluate", str(tmp_path / "evil.zip"), "--env", ENV, "--env-kwargs", "n_objects=1",
                     "max_episode_steps=8", "--episodes", "1", "--no-progress"]) == 0  # fmt: skip
    two_objects = gym.make(ENV, n_objects=2, max_episode_steps=8)
    load_model(tmp_path / "evil.zip", two_objects)  # the transfer path reads no pickle either
    assert not (tmp_path / "owned.txt").exists()
    # an entry with no safe replacement is refused, naming the opt-in
    craft(dair_zip, tmp_path / "strange.zip", key="policy_class")
    with zipfile.ZipFile(tmp_path / "strange.zip") as archive:
        data = json.loads(archive.read("data"))
    data["mystery"] = data["policy_class"]
    rewrite(tmp_path / "strange.zip", data)
    with pytest.raises(ValueError, match="--trust-model"):
        load_model(tmp_path / "strange.zip", env)
    assert not (tmp_path / "owned.txt").exists()
    # --trust-model is the explicit opt-in to SB3's own loading, pickles included
    with pytest.raises(Exception):  # noqa: B017  (SB3 fails after the payload ran: the file is no model)
        load_model(tmp_path / "evil.zip", env, trust_model=True)
    assert (tmp_path / "owned.txt").read_text() == "owned"


def rewrite(path: Path, data: dict) -> None:
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


def test_models_remember_their_task(dair_zip, tmp_path):
    from sb3_dair import transfer

    with zipfile.ZipFile(dair_zip) as archive:
        record = json.loads(archive.read("data"))["trained_task"]
    assert record["env_id"] == ENV and not record["vec_normalize"]
    assert record["task_class"] == "bimanual_gym.tasks.rearrange.Rearrange"
    door = gym.make("BimanualPointPushDoor-v0", max_episode_steps=8)
    assert door.observation_space["robots"] == gym.make(ENV).observation_space["robots"]
    with pytest.raises(ValueError, match=r"trained on another task.*--allow-other-task"):
        load_model(dair_zip, door)
    with pytest.raises(ValueError, match="trained on another task"):
        transfer(str(dair_zip), door)
    model, _, transferred = load_model(dair_zip, door, allow_other_task=True)
    assert transferred and model.observation_space == door.observation_space
    # a zip without the record (older versions, other libraries) still loads, with a warning
    with zipfile.ZipFile(dair_zip) as archive:
        data = json.loads(archive.read("data"))
    del data["trained_task"]
    old = tmp_path / "old.zip"
    old.write_bytes(dair_zip.read_bytes())
    rewrite(old, data)
    with pytest.warns(UserWarning, match="does not record the task"):
        load_model(old, gym.make(ENV, n_objects=1, max_episode_steps=8))


def test_vecnormalize_is_found_applied_and_read_without_code(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    venv = VecNormalize(make_vec_env(ENV, n_envs=1, env_kwargs=dict(n_objects=1, max_episode_steps=8)))
    model = SAC("DairPolicy", venv, policy_kwargs=dict(embed_dim=8, head_dim=8), **TINY)
    model.learn(30)
    model.save(tmp_path / "run" / "model.zip")
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    with pytest.raises(FileNotFoundError, match="VecNormalize"):
        load_model(tmp_path / "run" / "model.zip", env)
    venv.save(tmp_path / "run" / "vecnormalize.pkl")
    loaded, _, _ = load_model(tmp_path / "run" / "model.zip", env)
    assert isinstance(loaded, NormalizedModel)
    observation, _ = env.reset(seed=0)
    expected = venv.normalize_obs(observation)
    actual = loaded.statistics.normalize_obs(observation)
    assert all((expected[key] == actual[key]).all() for key in expected)
    assert (loaded.predict(observation, deterministic=True)[0] == model.predict(expected, deterministic=True)[0]).all()
    # a statistics file that names anything else is refused before it runs
    (tmp_path / "run" / "vecnormalize.pkl").write_bytes(pickle.dumps(Owned()))
    with pytest.raises(ValueError, match="refused"):
        load_vecnormalize(tmp_path / "run" / "vecnormalize.pkl")
    assert not (tmp_path / "owned.txt").exists()


def test_zoo_check_runs_on_its_own(tmp_path):
    """``python -m sb3_dair.zoo check`` in a fresh process, nothing registered beforehand."""
    files = [ROOT / "zoo_configs" / "dair_cpu.yml", ROOT / "zoo_configs" / "curriculum_cpu.yml"]
    result = run("sb3_dair.zoo", "check", *files, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "2 config file(s) OK" in result.stdout


def test_zoo_trained_agent_is_loaded_without_pickles(dair_zip, tmp_path, monkeypatch):
    import argparse

    from sb3_dair.zoo.experiment import ZooExperimentManager

    monkeypatch.chdir(tmp_path)
    (tmp_path / "agent").mkdir()
    craft(dair_zip, tmp_path / "agent" / "evil.zip")
    manager = ZooExperimentManager(
        argparse.Namespace(), "dair", ENV, str(tmp_path / "logs"), trained_agent=str(tmp_path / "agent" / "evil.zip"),
        config=str(ROOT / "zoo_configs" / "dair_cpu.yml"), device="cpu",
    )  # fmt: skip
    model, _ = manager.setup_experiment()  # rl_zoo3's public entry loads --trained-agent through the launcher's loader
    assert model.num_timesteps == 30 and not (tmp_path / "owned.txt").exists()
    # a replay buffer beside it that names anything but buffers and arrays is refused before it is built
    (tmp_path / "agent" / "replay_buffer.pkl").write_bytes(pickle.dumps(Owned()))
    with pytest.raises(ValueError, match="refused"):
        manager.setup_experiment()
    assert not (tmp_path / "owned.txt").exists()
