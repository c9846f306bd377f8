"""The generalisation table from tiny models: DAIR transfers to more objects, an MLP model only runs on its own."""

import csv
import json
from pathlib import Path

import pytest
import stable_baselines3 as sb3
import yaml
from stable_baselines3.common.env_util import make_vec_env

from sb3_dair import SAC, DairPolicy
from sb3_dair.generalization import PAPER_SETTINGS, Setting, main

ENV = "BimanualPointRearrange-v0"


def tiny_model(path, seed, mlp=False):
    env = make_vec_env(ENV, n_envs=1, env_kwargs=dict(n_objects=1), seed=seed)
    if mlp:
        model = sb3.SAC("MultiInputPolicy", env, learning_starts=50, batch_size=16, policy_kwargs=dict(net_arch=[8]))
    else:
        model = SAC(DairPolicy, env, learning_starts=50, batch_size=16, policy_kwargs=dict(embed_dim=8), seed=seed)
    model.learn(60)
    model.save(path)
    return str(path) + ".zip"


def test_setting_parse():
    assert Setting.parse("2->3") == Setting(train=2, test=3, label="2->3")
    assert Setting.parse("2->2").label == "2"
    assert Setting.parse(PAPER_SETTINGS["BimanualStackTower-v0"][-1]).env_kwargs == {"n_towers": 2}
    with pytest.raises(ValueError):
        Setting.parse("2-3")


def test_generalization_table_from_tiny_models(tmp_path, capsys):
    dair = [tiny_model(tmp_path / f"dair_{seed}", seed) for seed in (0, 1)]
    mlp = tiny_model(tmp_path / "mlp", 0, mlp=True)
    # a curriculum output folder holding the second DAIR model as its one-object stage
    run = tmp_path / "run" / "dair"
    (run / f"{ENV}_1").mkdir(parents=True)
    (run / "curriculum.json").write_text("{}")
    (run / f"{ENV}_1" / f"{ENV}.zip").write_bytes(Path(dair[1]).read_bytes())
    (run / f"{ENV}_1" / "metrics.json").write_text(json.dumps({"n_objects": 1, "model": f"elsewhere/{ENV}.zip"}))
    manifest = {
        "env": ENV,
        "episodes": 2,
        "settings": ["1->1", "1->2"],
        "methods": {
            "DAIR": {"models": {1: [dair[0]]}, "runs": ["run/dair"]},
            "SAC+MLP": {"models": {1: [mlp]}},
        },
    }
    (tmp_path / "manifest.yml").write_text(yaml.safe_dump(manifest))
    assert main([str(tmp_path / "manifest.yml"), "-o", str(tmp_path / "out" / "table")]) == 0
    markdown = (tmp_path / "out" / "table.md").read_text()
    cells = [[cell.strip() for cell in line.strip("|").split("|")] for line in markdown.splitlines()]
    assert cells[0] == ["Method", "1", "1->2"]
    assert cells[2][0] == "DAIR" and all("±" in cell for cell in cells[2][1:])
    assert cells[3][0] == "SAC+MLP" and "±" in cells[3][1] and cells[3][2] == "n/a"
    assert markdown in capsys.readouterr().out
    with open(tmp_path / "out" / "table.csv") as file:
        rows = list(csv.DictReader(file))
    assert [(row["method"], row["setting"], row["seeds"]) for row in rows] == [
        ("DAIR", "1", "2"),
        ("DAIR", "1->2", "2"),
        ("SAC+MLP", "1", "1"),
        ("SAC+MLP", "1->2", "0"),
    ]
    assert 0.0 <= float(rows[1]["success_mean"]) <= 1.0 and len(rows[1]["per_seed"].split()) == 2


def test_manifest_is_checked_whole_before_any_episode(tmp_path):
    from sb3_dair.generalization import check_manifest, generalization_table

    model = tiny_model(tmp_path / "dair", 0)
    good = {"env": ENV, "episodes": 1, "settings": ["1->1", "1->2"], "methods": {"DAIR": {"models": {1: [model]}}}}
    for bad, match in [
        ({"episode": 2}, "unknown manifest key"),
        ({"episodes": 0}, "episodes must be a whole number >= 1"),
        ({"episodes": "2"}, "episodes must be a whole number"),
        ({"env": "NoSuchEnv-v0"}, "not a bimanual_gym env"),
        ({"settings": ["1-2"]}, "a->b"),
        ({"methods": {"DAIR": {"model": {1: [model]}}}}, "unknown method key"),
        ({"methods": {"DAIR": {"models": {1: [model, str(tmp_path / "missing.zip")]}}}}, "model file not found"),
    ]:
        with pytest.raises((ValueError, FileNotFoundError), match=match):
            check_manifest({**good, **bad})
    without_env = {key: value for key, value in good.items() if key != "env"}
    assert main_error(tmp_path, without_env) == "error: the manifest needs 'env'"
    assert not list(tmp_path.glob("out*"))  # nothing was computed or written

    tables = []
    rows = generalization_table(good, on_cell=lambda rows: tables.append(len(rows)))
    assert tables == [1, 2] and [row["setting"] for row in rows] == ["1", "1->2"]  # written cell by cell


def main_error(tmp_path, manifest):
    import subprocess
    import sys

    (tmp_path / "manifest.yml").write_text(yaml.safe_dump(manifest))
    command = [
        sys.executable,
        "-m",
        "sb3_dair.generalization",
        str(tmp_path / "manifest.yml"),
        "-o",
        str(tmp_path / "out"),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    return result.stderr.strip().splitlines()[-1]
