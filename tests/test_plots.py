"""Heatmap, video and learning-curve commands write non-empty files of the right kind; the plotting helpers."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ENV_ARGS
from stable_baselines3 import SAC
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

from sb3_dair.callbacks import BimanualMetricsCallback
from sb3_dair.cli import default_heatmap_title, main
from sb3_dair.plots import draw_attention_bars, load_run, parse_run_specs, plot_attention_step
from sb3_dair.plots.curves import mean_curve

PNG, GIF = b"\x89PNG\r\n\x1a\n", b"GIF8"
ROOT = Path(__file__).resolve().parents[1]
ENV = "BimanualPointRearrange-v0"


def is_mp4(data: bytes) -> bool:
    return data[4:8] == b"ftyp"


@pytest.mark.parametrize(("step", "title"), [(None, None), (2, "DAIR, seed 0")])
def test_heatmap_command(tiny_models, tmp_path, step, title):
    output = tmp_path / "attention.png"
    extra = ([] if step is None else ["--step", str(step)]) + ([] if title is None else ["--title", title])
    assert main(["heatmap", str(tiny_models["dair"]), *ENV_ARGS, "--output", str(output), *extra]) == 0
    assert output.read_bytes().startswith(PNG)


def test_heatmap_default_title_names_the_run():
    title = default_heatmap_title("results/cpu_repro/runs/push_door/dair/seed0/model.zip", ENV, 100000)
    assert title == f"push_door/dair/seed0/model, {ENV}, env seed 100000"
    assert default_heatmap_title("model.zip", ENV, 3) == f"model, {ENV}, env seed 3"


def test_heatmap_errors(tiny_models, tmp_path, capsys):
    output = str(tmp_path / "a.png")
    assert main(["heatmap", str(tiny_models["sac"]), *ENV_ARGS, "--output", output]) == 2
    assert "without attention" in capsys.readouterr().err
    assert main(["heatmap", str(tiny_models["dair"]), *ENV_ARGS, "--output", output, "--step", "99"]) == 2
    assert "--step must be in [0, 7]" in capsys.readouterr().err


@pytest.mark.parametrize(("algo", "suffix", "attention"), [("dair", ".gif", True), ("sac", ".mp4", False)])
def test_video_command(tiny_models, tmp_path, algo, suffix, attention):
    output = tmp_path / f"rollout{suffix}"
    args = ["video", str(tiny_models[algo]), *ENV_ARGS, "--width", "64", "--height", "48", "--output", str(output)]
    assert main(args + (["--attention"] if attention else [])) == 0
    data = output.read_bytes()
    assert len(data) > 100 and (data.startswith(GIF) if suffix == ".gif" else is_mp4(data))


def test_video_errors(tiny_models, tmp_path, capsys):
    assert main(["video", str(tiny_models["dair"]), *ENV_ARGS, "--output", str(tmp_path / "v.avi")]) == 2
    assert "--output must end with .mp4 or .gif" in capsys.readouterr().err
    args = ["video", str(tiny_models["sac"]), *ENV_ARGS, "--attention", "--output", str(tmp_path / "v.gif")]
    assert main(args) == 2 and "without attention" in capsys.readouterr().err


def test_attention_bars_drawn_in_the_corner():
    frame = np.full((48, 64, 3), 200, dtype=np.uint8)
    drawn = draw_attention_bars(frame, np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    assert drawn.shape == frame.shape and (frame == 200).all()  # a copy
    assert (drawn[:6, :] == 200).all() and (drawn[:, 40:] == 200).all()  # top and right untouched
    assert (drawn[-1] != 200).any()
    with pytest.raises(ValueError, match="N \\+ M"):
        plot_attention_step(np.ones((2, 2)) / 2)


def write_progress(path, steps, success):
    path.mkdir(parents=True)
    lines = ["time/total_timesteps,rollout/success_rate,eval/success_rate,eval/conflict_rate"]
    lines += [f"{s},0.5,{v},{v / 2}" for s, v in zip(steps, success, strict=True)]
    lines.append(f"{steps[-1] + 1},0.5,,")  # a rollout-only dump
    (path / "progress.csv").write_text("\n".join(lines) + "\n")


def tiny_sac(monitor_dir=None, **kwargs) -> SAC:
    env = make_vec_env(
        "BimanualPointRearrange-v0",
        n_envs=1,
        env_kwargs=dict(n_objects=1, max_episode_steps=10),
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        monitor_kwargs=dict(info_keywords=("is_success",)),
    )
    return SAC("MultiInputPolicy", env, learning_starts=20, batch_size=8, policy_kwargs=dict(net_arch=[8]), **kwargs)


def test_curves_from_progress_tensorboard_and_monitor_logs(tmp_path):
    # a real SB3 run (rollout/ criteria to CSV and TensorBoard, monitor log) beside hand-made seeds of two methods
    real = tmp_path / "sac" / "seed0"
    model = tiny_sac(real)
    model.set_logger(configure(str(real), ["csv", "tensorboard"]))
    model.learn(60, callback=BimanualMetricsCallback(), log_interval=1)
    from_csv = load_run(real, ["success_rate", "conflict_rate"])  # the run folder: progress.csv first
    assert from_csv["success_rate"][:, 0].tolist() == [10, 20, 30, 40, 50, 60] and len(from_csv["conflict_rate"]) == 6
    (events,) = real.glob("events.out.tfevents.*")
    from_events = load_run(events, ["success_rate", "conflict_rate"])
    for metric, curve in from_csv.items():
        np.testing.assert_allclose(from_events[metric], curve, rtol=1e-6)  # TensorBoard stores float32

    monitor_only = tmp_path / "monitor" / "seed0"
    monitor_only.mkdir(parents=True)
    (real / "0.monitor.csv").rename(monitor_only / "0.monitor.csv")
    from_monitor = load_run(monitor_only, window=100)["success_rate"]
    np.testing.assert_allclose(from_monitor, from_csv["success_rate"])  # SB3's stats window: all 6 episodes
    assert np.array_equal(load_run(monitor_only / "0.monitor.csv")["success_rate"], from_monitor)
    for seed, success in enumerate(([0.0, 0.5, 1.0], [0.0, 0.2, 0.4])):
        write_progress(tmp_path / "dair" / f"seed{seed}", [0, 100, 200], success)
    eval_run = load_run(tmp_path / "dair" / "seed0" / "progress.csv", ["success_rate"])
    assert eval_run["success_rate"].tolist() == [[0, 0.0], [100, 0.5], [200, 1.0]]  # eval/ preferred, blanks dropped
    assert load_run(tmp_path / "dair" / "seed0", ["success_rate"], source="rollout")["success_rate"].shape == (4, 2)

    specs = [str(tmp_path / "dair" / "seed0"), str(tmp_path / "dair" / "seed1"), f"SAC+MLP={real}", str(monitor_only)]
    assert list(parse_run_specs(specs)) == ["dair", "SAC+MLP", "monitor"]
    output = tmp_path / "curves.png"
    assert main(["curves", *specs, "--metrics", "success_rate", "conflict_rate", "--output", str(output)]) == 0
    assert output.read_bytes().startswith(PNG)


def test_curves_of_a_tensorboard_log_dir(tmp_path, capsys):
    model = tiny_sac(tensorboard_log=str(tmp_path / "tb"))
    model.learn(40, callback=BimanualMetricsCallback(), log_interval=1, tb_log_name="dair")
    run = tmp_path / "tb" / "dair_1"  # SB3's tensorboard_log / tb_log_name_<k>
    curves = load_run(run, ["success_rate", "domination_rate", "finish_steps"])
    assert curves["success_rate"][:, 0].tolist() == [10, 20, 30, 40]
    assert ((curves["success_rate"][:, 1] >= 0) & (curves["success_rate"][:, 1] <= 1)).all()
    output = tmp_path / "curves.png"
    assert main(["curves", f"DAIR={run}", "--metrics", "success_rate", "conflict_rate", "--output", str(output)]) == 0
    assert output.read_bytes().startswith(PNG) and "DAIR: 1 seeds" in capsys.readouterr().out
    assert main(["curves", str(run), "--source", "eval", "--output", str(output)]) == 2
    assert "none of the keys ['eval/success_rate'" in capsys.readouterr().err
    assert main(["curves", str(run.parent), "--output", str(output)]) == 2
    assert "its subfolders ['dair_1'] are TensorBoard runs" in capsys.readouterr().err


def test_curves_of_a_zoo_run_logged_to_tensorboard(tmp_path):
    # with -tb the launcher writes no progress.csv: rl_zoo3 logs to TENSORBOARD_LOG/ENV/ALGO-CLASS_<k>
    env = {**os.environ, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    command = [
        sys.executable, "-m", "sb3_dair.zoo", "train", "--algo", "dair", "--env", ENV, "--gym-packages", "bimanual_gym",
        "--conf-file", str(ROOT / "zoo_configs" / "dair_cpu.yml"), "-n", "240", "-f", str(tmp_path / "logs"),
        "-tb", str(tmp_path / "tb"), "--seed", "0", "--eval-freq", "-1", "--num-threads", "1",
        "-params", "learning_starts:100", "n_envs:2", "policy_kwargs:dict(embed_dim=8)", "batch_size:32",
    ]  # fmt: skip
    result = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert not list((tmp_path / "logs").rglob("progress.csv"))
    (run,) = (tmp_path / "tb" / ENV).iterdir()
    curves = load_run(run, ["success_rate", "domination_rate", "conflict_rate"])
    assert len(curves["success_rate"]) >= 2 and len(curves["conflict_rate"]) == len(curves["success_rate"])
    output = tmp_path / "curves.png"
    assert main(["curves", f"dair={run}", f"dair_monitor={tmp_path / 'logs' / 'dair' / f'{ENV}_1'}",
                 "--metrics", "success_rate", "--output", str(output)]) == 0  # fmt: skip
    assert output.read_bytes().startswith(PNG)


def test_curve_statistics_and_errors(tmp_path, capsys):
    steps, mean, std = mean_curve([np.array([[0, 0.0], [10, 1.0]]), np.array([[0, 0.0], [5, 0.0]])], n_points=3)
    assert steps.tolist() == [0.0, 2.5, 5.0] and mean.tolist() == [0.0, 0.125, 0.25] and std[-1] == 0.25
    assert main(["curves", str(tmp_path / "nothing"), "--output", str(tmp_path / "c.png")]) == 2
    assert "run log not found" in capsys.readouterr().err
    assert main(["curves", str(tmp_path), "--metrics", "reward", "--output", str(tmp_path / "c.png")]) == 2
    assert "unknown --metrics" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("files", "given", "message"),
    [
        ({}, ".", "holds neither a progress.csv, TensorBoard event files"),
        ({"progress.csv": "a,b\n1,2\n"}, ".", "no numeric 'time/total_timesteps' column"),
        ({"progress.csv": ""}, ".", "is not an SB3 progress.csv"),
        ({"0.monitor.csv": "r,l,t\n1,10,0.1\n"}, ".", "is not a Monitor log"),
        ({"0.monitor.csv": '#{"t_start": 0}\nr,l,t\n1,10,0.1\n'}, ".", "no is_success column"),
        ({"0.monitor.csv": '#{"t_start": 0}\nr,l,t\n', "1.monitor.csv": ""}, "0.monitor.csv", "give its folder"),
    ],
)
def test_curves_reject_bad_logs(tmp_path, capsys, files, given, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    assert main(["curves", str(tmp_path / given), "--output", str(tmp_path / "c.png")]) == 2
    assert message in capsys.readouterr().err
