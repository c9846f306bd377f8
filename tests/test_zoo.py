"""RL Zoo integration: config files, the launcher (train / enjoy / Optuna search) in subprocesses."""

import argparse
import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import bimanual_gym
from sb3_dair import CPU_ENV_ID, CPU_N_ENVS, cpu_env_kwargs, cpu_preset, paper_preset
from sb3_dair.dair.presets import PAPER_TRAIN_FREQ
from sb3_dair.zoo import CONFIG_ALGOS, check_config, load_entry, register_algos
from sb3_dair.zoo.config import check_entry, config_algo
from sb3_dair.zoo.experiment import ZooExperimentManager

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "zoo_configs"
ALGO_FILES = sorted(path for path in CONFIGS.glob("*.yml") if not path.stem.startswith("curriculum"))
PAPER_FILES = [path for path in ALGO_FILES if not path.stem.endswith("_cpu")]
ENV = "BimanualPointRearrange-v0"
#: tiny settings for a few hundred steps
TINY = ["learning_starts:100", "n_envs:2", "policy_kwargs:dict(embed_dim=8)", "batch_size:32"]


@pytest.fixture(scope="module", autouse=True)
def registered():
    register_algos()


def zoo(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    command = [sys.executable, "-m", "sb3_dair.zoo", *args]
    result = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result


def test_every_algorithm_has_paper_and_cpu_files():
    assert {config_algo(path) for path in PAPER_FILES} == set(CONFIG_ALGOS.values())
    assert {path.stem for path in ALGO_FILES} == {f"{stem}{suffix}" for stem in CONFIG_ALGOS for suffix in ("", "_cpu")}


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yml")), ids=lambda path: path.name)
def test_config_file_is_valid(path):
    assert check_config(path) == []


@pytest.mark.parametrize("path", PAPER_FILES, ids=lambda path: path.name)
def test_paper_files_cover_every_task_at_paper_hyperparameters(path):
    assert PAPER_TRAIN_FREQ == (2, "episode")  # the paper: "We update the network parameters after every two episodes"
    content = yaml.safe_load(path.read_text())
    assert set(content) == set(bimanual_gym.ENV_IDS)
    for env_id in content:
        entry = load_entry(path, env_id)
        assert (entry["learning_rate"], entry["gamma"], entry["buffer_size"], entry["batch_size"]) == (
            1e-4,
            0.98,
            1e6,
            512,
        )
        assert entry["replay_buffer_kwargs"] == dict(n_sampled_goal=4, goal_selection_strategy="future")
        # One schedule for the paper's settings: the zoo files and paper_preset() agree on it.
        preset = paper_preset()
        assert (tuple(entry["train_freq"]), entry["gradient_steps"]) == (preset["train_freq"], preset["gradient_steps"])
        if entry["policy"] == "DairPolicy":
            assert entry["policy_kwargs"] == paper_preset()["policy_kwargs"]
        if ("Box" in env_id or "Door" in env_id) and "Point" not in env_id:  # the Fetch tasks of appendix B
            assert entry["n_timesteps"] == 1e7


@pytest.mark.parametrize("stem", ["dair_cpu", "attention_cpu", "sac_mlp_cpu", "maddpg_cpu"])
def test_cpu_files_follow_the_cpu_preset_and_task(stem):
    entry = load_entry(CONFIGS / f"{stem}.yml", CPU_ENV_ID)
    assert entry["env_kwargs"] == cpu_env_kwargs()
    assert entry["n_envs"] == CPU_N_ENVS
    preset = cpu_preset()
    shared = ("learning_rate", "gamma", "tau", "buffer_size", "batch_size", "learning_starts", "gradient_steps")
    assert {key: entry[key] for key in shared} == {key: preset[key] for key in shared}
    assert entry["replay_buffer_kwargs"] == preset["replay_buffer_kwargs"]
    if entry["policy"] == "DairPolicy":
        assert entry["policy_kwargs"] == preset["policy_kwargs"]
        assert entry["dair_coef"] == (0.0 if stem == "attention_cpu" else preset["dair_coef"])


def test_curriculum_budgets_are_table_4():
    content = yaml.safe_load((CONFIGS / "curriculum.yml").read_text())
    budgets = {env_id: [stage["n_timesteps"] for stage in entry["stages"]] for env_id, entry in content.items()}
    assert budgets == {"BimanualStackTower-v0": [2e6, 6e6, 9e6], "BimanualRearrange-v0": [1e6, 3e6, 5e6]}


@pytest.mark.parametrize(
    "typo",
    [
        {"learning_rat": 1e-3},
        {"policy_kwargs": "dict(embed_dimm=8)"},
        {"replay_buffer_kwargs": "dict(n_sampled_goals=4)"},
        {"env_kwargs": {"n_object": 2}},
        {"policy": "DairPolcy"},
        {"callback": ["sb3_dair.callbacks.NoSuchCallback"]},
        {"monitor_kwargs": "dict()"},
    ],
)
def test_check_catches_typos(typo):
    entry = {**yaml.safe_load((CONFIGS / "dair_cpu.yml").read_text())[ENV], **typo}
    assert check_entry("dair", ENV, entry) != []
    assert check_entry("dair", "BimanualNoSuchTask-v0", entry) != []


def test_command_line_env_kwargs_update_the_config(tmp_path):
    manager = ZooExperimentManager(
        argparse.Namespace(), "dair", ENV, str(tmp_path), env_kwargs={"n_objects": 2},
        config=str(CONFIGS / "dair_cpu.yml"),
    )  # fmt: skip
    hyperparams, saved = manager.read_hyperparameters()
    assert hyperparams["env_kwargs"] == saved["env_kwargs"] == cpu_env_kwargs(n_objects=2)
    assert manager.env_kwargs == {"n_objects": 2}


def test_launcher_trains_dair_and_enjoy_record_video_load_it(tmp_path):
    result = zoo(
        "train", "--algo", "dair", "--env", ENV, "--gym-packages", "bimanual_gym",
        "--conf-file", str(CONFIGS / "dair_cpu.yml"), "-n", "400", "-f", str(tmp_path / "logs"),
        "--seed", "0", "--eval-freq", "-1", "--num-threads", "1", "-params", *TINY,
        cwd=tmp_path,
    )  # fmt: skip
    assert "rollout/domination_rate" in result.stdout or "domination_rate" in result.stdout
    run = tmp_path / "logs" / "dair" / f"{ENV}_1"
    assert (run / f"{ENV}.zip").is_file()
    assert {"config.yml", "args.yml", "command.txt"} <= {path.name for path in (run / ENV).iterdir()}
    with open(run / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    assert {"rollout/success_rate", "rollout/domination_rate", "rollout/conflict_rate"} <= set(rows[-1])
    monitor = (run / "0.monitor.csv").read_text().splitlines()
    assert monitor[1].split(",")[-1] == "is_success" and len(monitor) > 2

    result = zoo(
        "enjoy", "--algo", "dair", "--env", ENV, "--gym-packages", "bimanual_gym", "-f", str(tmp_path / "logs"),
        "--exp-id", "1", "-n", "60", "--no-render", "--num-threads", "1",
        cwd=tmp_path,
    )  # fmt: skip
    assert f"Episode Length {cpu_env_kwargs()['steps_per_object']}" in result.stdout  # the CPU-sized task, 1 disc

    # record_video reads the env_kwargs (n_objects) from args.yml, where ZooExperimentManager records them
    zoo("record_video", "--algo", "dair", "--env", ENV, "-f", str(tmp_path / "logs"), "--exp-id", "1", "-n", "10",
        "-o", str(tmp_path / "videos"), cwd=tmp_path)  # fmt: skip
    assert list((tmp_path / "videos").glob("*.mp4"))


def test_launcher_optuna_search_for_dair(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    zoo(
        "train", "--algo", "dair", "--env", ENV, "--gym-packages", "bimanual_gym",
        "--conf-file", str(CONFIGS / "dair_cpu.yml"), "-n", "150", "-f", str(tmp_path / "logs"), "--seed", "0",
        "--num-threads", "1", "-params", "learning_starts:50", "n_envs:1", "policy_kwargs:dict(embed_dim=8)",
        "--optimize", "--storage", storage, "--study-name", "dair_point", "--n-trials", "2", "--n-evaluations", "1",
        "--eval-episodes", "1", "--no-optim-plots", "--sampler", "random", "--pruner", "none",
        cwd=tmp_path,
    )  # fmt: skip
    import optuna

    study = optuna.load_study(study_name="dair_point", storage=storage)
    complete = [trial for trial in study.trials if trial.state == optuna.trial.TrialState.COMPLETE]
    assert len(complete) == 2 and "dair_coef" in complete[0].params
    assert list((tmp_path / "logs" / "dair").glob("report_*.csv"))


def test_launcher_rejects_unknown_command(capsys):
    from sb3_dair.zoo.__main__ import main

    assert main(["fly"]) == 2
    assert main(["check", str(CONFIGS / "dair.yml")]) == 0
