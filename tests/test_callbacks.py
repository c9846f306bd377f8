"""The metrics callback and the evaluation helper on real SB3 runs."""

import csv

import gymnasium as gym
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor

import bimanual_gym  # noqa: F401
from sb3_dair.callbacks import LOGGED_KEYS, BimanualEvalCallback, BimanualMetricsCallback
from sb3_dair.evaluation import evaluate_bimanual


def test_metrics_reach_progress_csv_with_two_envs(tmp_path):
    env = make_vec_env("BimanualPointRearrange-v0", n_envs=2, env_kwargs=dict(n_objects=1, max_episode_steps=20))
    model = SAC("MultiInputPolicy", env, learning_starts=20, batch_size=32, policy_kwargs=dict(net_arch=[16]))
    model.set_logger(configure(str(tmp_path), ["csv"]))
    callback = BimanualMetricsCallback()
    model.learn(200, callback=callback, log_interval=1)
    assert len(callback.episodes) == 10  # 100 steps per env, episodes of 20
    with open(tmp_path / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    # SB3 dumps once per env that finished in a step; the metrics are in the first dump of each such step
    filled = [row for row in rows if row.get("rollout/conflict_rate")]
    assert len(filled) == 5
    for key in ("domination_rate", "conflict_rate", "contact_rate", "finish_steps", "untouched_episodes"):
        assert filled[-1][f"rollout/{key}"] != "", key
    assert 0.0 <= float(filled[-1]["rollout/conflict_rate"]) <= 1.0
    assert int(filled[-1]["rollout/untouched_episodes"]) <= 10


def read_progress(path):
    with open(path / "progress.csv") as file:
        return list(csv.DictReader(file))


def test_eval_callback_logs_criteria_and_saves_best_model(tmp_path):
    kwargs = dict(n_objects=1, max_episode_steps=10)
    env = make_vec_env("BimanualPointRearrange-v0", n_envs=2, env_kwargs=kwargs)
    eval_env = make_vec_env("BimanualPointRearrange-v0", n_envs=2, env_kwargs=kwargs, seed=1)
    model = SAC("MultiInputPolicy", env, learning_starts=20, batch_size=16, policy_kwargs=dict(net_arch=[8]))
    model.set_logger(configure(str(tmp_path), ["csv"]))
    callback = BimanualEvalCallback(eval_env, n_eval_episodes=3, eval_freq=25, best_model_save_path=str(tmp_path))
    model.learn(100, callback=callback)  # 50 calls of 2 steps: evaluations at calls 25 and 50
    assert len(callback.evaluations_metrics) == 2 and callback.evaluations_metrics[-1]["episodes"] == 3
    rows = [row for row in read_progress(tmp_path) if row.get("eval/mean_reward")]
    assert len(rows) == 2
    for key in (*LOGGED_KEYS, "success_rate"):
        assert rows[-1][f"eval/{key}"] != "", key
    assert 0.0 <= float(rows[-1]["eval/conflict_rate"]) <= 1.0
    assert (tmp_path / "best_model.zip").is_file()


def test_eval_callback_works_with_dair_and_a_single_env(tmp_path):
    from sb3_dair import SAC as DairSAC

    env = Monitor(gym.make("BimanualPointRearrange-v0", n_objects=1, max_episode_steps=10))
    model = DairSAC("DairPolicy", env, learning_starts=10, batch_size=8, policy_kwargs=dict(embed_dim=8, head_dim=8))
    model.set_logger(configure(str(tmp_path), ["csv"]))
    eval_env = Monitor(gym.make("BimanualPointRearrange-v0", n_objects=1, max_episode_steps=10))
    callback = BimanualEvalCallback(eval_env, n_eval_episodes=2, eval_freq=15)
    model.learn(30, callback=[callback, BimanualMetricsCallback()])
    rows = read_progress(tmp_path)
    assert any(row.get("eval/mean_reward") and row["eval/untouched_episodes"] != "" for row in rows)
    assert any(row.get("rollout/conflict_rate") for row in rows)


def test_callback_rejects_foreign_envs():
    model = SAC("MlpPolicy", "Pendulum-v1", learning_starts=5, policy_kwargs=dict(net_arch=[8]))
    with pytest.raises(ValueError, match="bimanual_gym"):
        model.learn(10, callback=BimanualMetricsCallback())
    with pytest.raises(ValueError, match="bimanual_gym"):
        model.learn(10, callback=BimanualEvalCallback(Monitor(gym.make("Pendulum-v1")), eval_freq=1, n_eval_episodes=1))


def test_evaluate_bimanual_scores_any_model():
    env = gym.make("BimanualPointRearrange-v0", n_objects=1, max_episode_steps=15)
    model = SAC("MultiInputPolicy", env, policy_kwargs=dict(net_arch=[8]))
    summary = evaluate_bimanual(model, env, n_episodes=3)
    assert summary["episodes"] == 3
    touched = summary["episodes"] - summary["untouched_episodes"]
    assert touched == 0 or 0.5 <= summary["domination_rate"] <= 1.0
    assert 0.0 <= summary["success_rate"] <= 1.0
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate_bimanual(model, env, n_episodes=0)
