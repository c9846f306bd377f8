"""``python -m sb3_dair evaluate`` end to end on tiny saved models (DAIR, stock SAC+MLP, MADDPG), and its errors."""

import csv
import json
import os
import subprocess
import sys
import zipfile

import gymnasium as gym
import pytest
from conftest import ENV, ENV_ARGS

import bimanual_gym  # noqa: F401
from sb3_dair.cli import main, parse_env_kwargs
from sb3_dair.evaluation import load_model, read_model_data


def run_cli(*args):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run(
        [sys.executable, "-m", "sb3_dair", *map(str, args)], capture_output=True, text=True, env=env, timeout=120
    )


def test_evaluate_end_to_end_json(tiny_models, tmp_path):
    output = tmp_path / "results.json"
    result = run_cli(
        "evaluate", tiny_models["dair"], tiny_models["sac"], *ENV_ARGS, "--episodes", 2, "--output", output
    )
    assert result.returncode == 0, result.stderr
    assert "success %" in result.stdout and "all (2 models)" in result.stdout
    data = json.loads(output.read_text())
    assert [m["algo"] for m in data["models"]] == ["dair", "sac"]
    assert all(len(m["episode_metrics"]) == 2 and m["episodes"] == 2 for m in data["models"])
    assert data["aggregate"]["runs"] == 2 and data["aggregate"]["episodes"] == 4
    assert 0.0 <= data["aggregate"]["success_rate"] <= 1.0
    assert data["env_kwargs"] == {"n_objects": 1, "max_episode_steps": 8}
    assert data["regions"] == ["object0"] and data["required_regions"] == [True]
    for model in data["models"]:
        ends = [episode["regions_reached"] for episode in model["episode_metrics"]]
        assert model["goals_reached_by_region"] == [sum(end[0] for end in ends) / 2]


def test_evaluate_end_to_end_csv_with_transfer(tiny_models, tmp_path):
    output = tmp_path / "results.csv"
    env_args = ["--env", ENV, "--env-kwargs", "n_objects=2", "max_episode_steps=8"]
    result = run_cli("evaluate", tiny_models["dair"], *env_args, "--episodes", 2, "--output", output, "--no-progress")
    assert result.returncode == 0, result.stderr
    with open(output) as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 1 and rows[0]["algo"] == "dair" and rows[0]["transferred"] == "True"
    assert rows[0]["episodes"] == "2" and "domination_rate" in rows[0] and "finish_steps_std" in rows[0]
    # one column per region, named after it, instead of a list in one cell
    assert {"goals_reached_object0", "goals_reached_object1", "goals_reached_object1_std"} <= set(rows[0])
    assert "goals_reached_by_region" not in rows[0]


def test_chance_names_the_helper_region(tmp_path):
    output = tmp_path / "chance.json"
    env_args = ["--env", "BimanualPointPushDoor-v0", "--env-kwargs", "max_episode_steps=5"]
    result = run_cli("chance", *env_args, "--episodes", 2, "--output", output, "--no-progress")
    assert result.returncode == 0, result.stderr
    assert "goals reached by region: object0 / door (helper)" in result.stdout and "by region %" in result.stdout
    data = json.loads(output.read_text())
    assert data["regions"] == ["object0", "door"] and data["required_regions"] == [True, False]
    assert len(data["models"][0]["goals_reached_by_region"]) == 2


def test_algorithm_detection(tiny_models):
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    for algo, path in tiny_models.items():
        assert read_model_data(path)["algo"] == algo
        model, detected, transferred = load_model(path.with_suffix(""), env)  # ".zip" may be left out
        assert detected == algo and not transferred and model.observation_space == env.observation_space
    assert main(["evaluate", str(tiny_models["maddpg"]), *ENV_ARGS, "--episodes", "1", "--algo", "maddpg"]) == 0


def test_clear_errors(tiny_models, tmp_path, capsys):
    def error(*args):
        assert main([*map(str, args)]) == 2
        return capsys.readouterr().err

    assert "model file not found" in error("evaluate", tmp_path / "missing.zip", *ENV_ARGS)
    (tmp_path / "garbage.zip").write_bytes(b"not a zip at all")
    assert "not a valid Stable-Baselines3 model zip" in error("evaluate", tmp_path / "garbage.zip", *ENV_ARGS)
    with zipfile.ZipFile(tmp_path / "empty.zip", "w") as archive:
        archive.writestr("other.txt", "x")
    assert "not a valid Stable-Baselines3 model zip" in error("evaluate", tmp_path / "empty.zip", *ENV_ARGS)
    two_objects = ["--env", ENV, "--env-kwargs", "n_objects=2", "max_episode_steps=8"]
    message = error("evaluate", tiny_models["sac"], *two_objects)
    assert "does not fit the env" in message and "Only DAIR models" in message
    assert "does not fit the env" in error("evaluate", tiny_models["dair"], "--env", "BimanualRearrange-v0")
    assert "cannot load" in error("evaluate", tiny_models["sac"], *ENV_ARGS, "--algo", "dair")
    assert "cannot make env" in error("evaluate", tiny_models["sac"], "--env", "NoSuchEnv-v0")
    assert "bad --env-kwargs" in error("evaluate", tiny_models["sac"], "--env", ENV, "--env-kwargs", "colour=3")
    assert "--output must end" in error("evaluate", tiny_models["sac"], *ENV_ARGS, "--output", tmp_path / "r.txt")


def test_parse_env_kwargs():
    assert parse_env_kwargs(["n_objects=3", "reward_type=sparse", "size=(1, 2)", "flag=True"]) == {
        "n_objects": 3,
        "reward_type": "sparse",
        "size": (1, 2),
        "flag": True,
    }
    with pytest.raises(ValueError, match="key=value"):
        parse_env_kwargs(["n_objects"])


def test_error_exit_status_in_subprocess(tmp_path):
    result = run_cli("evaluate", tmp_path / "missing.zip", *ENV_ARGS)
    assert result.returncode == 2 and result.stderr.strip().splitlines()[-1].startswith("error: model file not found")


def test_num_threads_flag_and_its_deprecated_alias(tiny_models, capsys):
    import torch

    args = [str(tiny_models["sac"]), *ENV_ARGS, "--episodes", "1", "--no-progress"]
    assert main(["--num-threads", "1", "evaluate", *args]) == 0 and torch.get_num_threads() == 1
    with pytest.warns(FutureWarning, match="--threads is deprecated"):
        assert main(["--threads", "1", "evaluate", *args]) == 0
    assert main(["--num-threads", "0", "evaluate", *args]) == 2
    assert "--num-threads must be >= 1" in capsys.readouterr().err


def test_chance_level_of_random_and_zero_actions(tmp_path, capsys):
    """``chance`` scores a policy that learns nothing on the same seeded episodes as ``evaluate``: reproducible per
    action seed, and the zero action never moves a disc."""
    outputs = []
    for name, policy, action_seeds in (("a", "random", ["3", "4"]), ("b", "random", ["3"]), ("zero", "zero", ["0"])):
        outputs.append(tmp_path / f"{name}.json")
        args = ["chance", "--policy", policy, "--action-seeds", *action_seeds, *ENV_ARGS, "--episodes", "3"]
        assert main([*args, "--seed", "7", "--output", str(outputs[-1]), "--no-progress"]) == 0
    first, again, zero = (json.loads(path.read_text()) for path in outputs)
    assert (
        "random actions (seed 3)" in capsys.readouterr().out and first["aggregate"]["model"] == "all (2 action seeds)"
    )
    assert first["models"][0] == again["models"][0] and first["policy"] == "random" and first["seed"] == 7
    assert first["aggregate"]["runs"] == 2 and again["aggregate"] is None  # two action seeds: also their aggregate
    assert zero["models"][0]["untouched_episodes"] == 3 and zero["models"][0]["success_rate"] == 0.0
    assert main(["chance", *ENV_ARGS, "--output", str(tmp_path / "table.md")]) == 2
    assert "--output must end with .json or .csv" in capsys.readouterr().err


def test_reference_policy_refuses_what_it_cannot_act_in():
    from sb3_dair.reference_policies import ReferencePolicy

    with pytest.raises(ValueError, match="kind must be one of"):
        ReferencePolicy(gym.spaces.Box(-1, 1, (2,)), "greedy")
    with pytest.raises(ValueError, match="action_space must be a bounded Box"):
        ReferencePolicy(gym.spaces.Discrete(3))
    with pytest.raises(ValueError, match="the zero action is outside"):
        ReferencePolicy(gym.spaces.Box(1, 2, (2,)), "zero")
    policy = ReferencePolicy(gym.spaces.Box(-1, 1, (4,)), "random", seed=0)
    assert all(policy.action_space.contains(policy.predict(None)[0]) for _ in range(20))
