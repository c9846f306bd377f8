"""Attention statistics: their values on attention whose answer is known, over a model's episodes, and the
``attention`` command."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from conftest import ENV, ENV_ARGS

from sb3_dair import SAC
from sb3_dair.attention_stats import ATTENTION_STATISTICS, attention_over_episodes, attention_statistics
from sb3_dair.cli import main
from sb3_dair.evaluation import run_episode


def test_disjoint_one_hot_attention():
    # robot 0 on region 0, robot 1 on region 1 (entities: robot 0, robot 1, region 0, region 1)
    attention = np.tile(np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]), (5, 1, 1))
    stats = attention_statistics(attention)
    assert set(stats) == set(ATTENTION_STATISTICS)
    expected = dict(dair_penalty=0.0, max_weight=1.0, entropy=0.0, self_weight=0.0, robots_weight=0.0)
    assert stats == pytest.approx({**expected, "regions_weight": 1.0, "same_top": 0.0})


def test_shared_and_uniform_attention():
    shared = np.tile(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]), (3, 1, 1))  # both robots on the one region
    stats = attention_statistics(shared)
    assert stats["dair_penalty"] == pytest.approx(2.0)  # N (N - 1), the most overlap there is
    assert stats["same_top"] == 1.0
    uniform = np.full((4, 2, 4), 0.25)
    stats = attention_statistics(uniform)
    assert stats["entropy"] == pytest.approx(math.log(4))
    assert stats["max_weight"] == pytest.approx(0.25)
    assert stats["self_weight"] == stats["robots_weight"] == pytest.approx(0.25)
    assert stats["regions_weight"] == pytest.approx(0.5)
    assert stats["dair_penalty"] == pytest.approx(2 * 0.25**2)


@pytest.mark.parametrize("shape", [(0, 2, 3), (4, 2, 2), (2, 3)])
def test_bad_shapes_are_refused(shape):
    with pytest.raises(ValueError, match=r"attention must have the shape \(T >= 1, N, N \+ M\)"):
        attention_statistics(np.full(shape, 0.5))


def test_statistics_over_episodes_are_those_of_the_recorded_attention(tiny_models):
    env = gym.make(ENV, n_objects=1, max_episode_steps=8)
    model = SAC.load(tiny_models["dair"], env=env)
    stats = attention_over_episodes(model, env, n_episodes=2, seed=5)
    recorded = np.concatenate([run_episode(model, env, 5 + k, attention=True).attention for k in range(2)])
    assert stats == {**attention_statistics(recorded), "episodes": 2, "steps": 16}
    assert stats["self_weight"] + stats["robots_weight"] + stats["regions_weight"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="n_episodes must be >= 1"):
        attention_over_episodes(model, env, n_episodes=0, seed=5)


def test_attention_command(tiny_models, tmp_path, capsys):
    output = tmp_path / "attention.json"
    command = ["attention", str(tiny_models["dair"]), *ENV_ARGS, "--episodes", "2", "--output", str(output)]
    assert main(command) == 0
    (row,) = json.loads(output.read_text())
    assert row["algo"] == "dair" and row["episodes"] == 2 and row["steps"] == 16
    assert set(ATTENTION_STATISTICS) <= set(row)
    assert "dair_penalty" in capsys.readouterr().out


def test_attention_command_errors(tiny_models, tmp_path, capsys):
    assert main(["attention", str(tiny_models["sac"]), *ENV_ARGS]) == 2
    assert "without attention" in capsys.readouterr().err
    assert main(["attention", str(tiny_models["dair"]), *ENV_ARGS, "--output", str(tmp_path / "a.txt")]) == 2
    assert "--output must end with one of" in capsys.readouterr().err
