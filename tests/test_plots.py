"""Heatmap, video and learning-curve commands write non-empty files of the right kind; the plotting helpers."""

import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from test_cli import ENV_ARGS, tiny_models  # noqa: F401  (session fixture)

from sb3_dair.callbacks import BimanualMetricsCallback
from sb3_dair.cli import main
from sb3_dair.plots import draw_attention_bars, load_run, parse_run_specs, plot_attention_step
from sb3_dair.plots.curves import mean_curve

PNG, GIF = b"\x89PNG\r\n\x1a\n", b"GIF8"


def is_mp4(data: bytes) -> bool:
    return data[4:8] == b"ftyp"


@pytest.mark.parametrize("step", [None, 2])
def test_heatmap_command(tiny_models, tmp_path, step):  # noqa: F811
    output = tmp_path / "attention.png"
    extra = [] if step is None else ["--step", str(step)]
    assert main(["heatmap", str(tiny_models["dair"]), *ENV_ARGS, "--output", str(output), *extra]) == 0
    assert output.read_bytes().startswith(PNG)


def test_heatmap_errors(tiny_models, tmp_path, capsys):  # noqa: F811
    output = str(tmp_path / "a.png")
    assert main(["heatmap", str(tiny_models["sac"]), *ENV_ARGS, "--output", output]) == 2
    assert "without attention" in capsys.readouterr().err
    assert main(["heatmap", str(tiny_models["dair"]), *ENV_ARGS, "--output", output, "--step", "99"]) == 2
    assert "--step must be in [0, 7]" in capsys.readouterr().err


@pytest.mark.parametrize(("algo", "suffix", "attention"), [("dair", ".gif", True), ("sac", ".mp4", False)])
def test_video_command(tiny_models, tmp_path, algo, suffix, attention):  # noqa: F811
    output = tmp_path / f"rollout{suffix}"
    args = ["video", str(tiny_models[algo]), *ENV_ARGS, "--width", "64", "--height", "48", "--output", str(output)]
    assert main(args + (["--attention"] if attention else [])) == 0
    data = output.read_bytes()
    assert len(data) > 100 and (data.startswith(GIF) if suffix == ".gif" else is_mp4(data))


def test_video_errors(tiny_models, tmp_path, capsys):  # noqa: F811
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


def test_curves_from_progress_and_monitor_logs(tmp_path):
    # a real SB3 run (rollout/ criteria, monitor log) beside hand-made seeds of two methods
    real = tmp_path / "sac" / "seed0"
    env = make_vec_env(
        "BimanualPointRearrange-v0",
        n_envs=1,
        env_kwargs=dict(n_objects=1, max_episode_steps=10),
        monitor_dir=str(real),
        monitor_kwargs=dict(info_keywords=("is_success",)),
    )
    model = SAC("MultiInputPolicy", env, learning_starts=20, batch_size=8, policy_kwargs=dict(net_arch=[8]))
    model.set_logger(configure(str(real), ["csv"]))
    model.learn(60, callback=BimanualMetricsCallback(), log_interval=1)
    assert len(load_run(real, ["success_rate", "conflict_rate"])["conflict_rate"]) == 6
    monitor_only = tmp_path / "monitor" / "seed0"
    monitor_only.mkdir(parents=True)
    (real / "0.monitor.csv").rename(monitor_only / "0.monitor.csv")
    assert load_run(monitor_only)["success_rate"].shape == (6, 2)
    for seed, success in enumerate(([0.0, 0.5, 1.0], [0.0, 0.2, 0.4])):
        write_progress(tmp_path / "dair" / f"seed{seed}", [0, 100, 200], success)
    eval_run = load_run(tmp_path / "dair" / "seed0" / "progress.csv", ["success_rate"])
    assert eval_run["success_rate"].tolist() == [[0, 0.0], [100, 0.5], [200, 1.0]]  # eval/ preferred, blanks dropped

    specs = [str(tmp_path / "dair" / "seed0"), str(tmp_path / "dair" / "seed1"), f"SAC+MLP={real}", str(monitor_only)]
    assert list(parse_run_specs(specs)) == ["dair", "SAC+MLP", "monitor"]
    output = tmp_path / "curves.png"
    assert main(["curves", *specs, "--metrics", "success_rate", "conflict_rate", "--output", str(output)]) == 0
    assert output.read_bytes().startswith(PNG)


def test_curve_statistics_and_errors(tmp_path, capsys):
    steps, mean, std = mean_curve([np.array([[0, 0.0], [10, 1.0]]), np.array([[0, 0.0], [5, 0.0]])], n_points=3)
    assert steps.tolist() == [0.0, 2.5, 5.0] and mean.tolist() == [0.0, 0.125, 0.25] and std[-1] == 0.25
    assert main(["curves", str(tmp_path / "nothing"), "--output", str(tmp_path / "c.png")]) == 2
    assert "run log not found" in capsys.readouterr().err
    assert main(["curves", str(tmp_path), "--metrics", "reward", "--output", str(tmp_path / "c.png")]) == 2
    assert "unknown --metrics" in capsys.readouterr().err
