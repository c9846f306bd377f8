"""The paper's generalisation table (Tables 1-2): success of models trained with ``a`` objects, run with ``b``.

``python -m sb3_dair.generalization MANIFEST.yml -o results/rearrange`` writes ``results/rearrange.md`` and
``results/rearrange.csv`` and prints the Markdown. Rows are methods, columns the ``a->b`` settings (``a->a`` is shown
as ``a``: the curriculum stage itself), cells the success rate in percent, mean +- std over seeds (one model per seed).
A manifest::

    env: BimanualRearrange-v0
    env_kwargs: {reward_type: informative}   # optional, for every setting
    episodes: 50                              # evaluation episodes per model and setting
    seed: 0                                   # seed of the first evaluation episode
    settings: ["2->3", "3->4"]                # optional: PAPER_SETTINGS[env] by default; or dicts
                                              # {label: "2->4 (2 towers)", train: 2, test: 4, env_kwargs: {n_towers: 2}}
    methods:
      DAIR:
        runs: [logs/seed0/dair, logs/seed1/dair]   # curriculum outputs (folders with curriculum.json), or
      Attention:
        models: {2: [a2_seed0.zip, a2_seed1.zip], 3: [a3_seed0.zip]}  # trained object count -> one zip per seed

Models are loaded with :func:`sb3_dair.evaluation.load_model`: DAIR / Attention models run on another object count
(:func:`sb3_dair.transfer`); fixed-input models (SAC+MLP, MADDPG+MLP) only on their own, other cells are ``n/a``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

import bimanual_gym  # noqa: F401  (registers the envs)
from bimanual_gym.metrics import aggregate
from sb3_dair.evaluation import evaluate_bimanual, load_model
from sb3_dair.zoo.config import read_yaml

#: the columns of the paper's Tables 1 (Stack Tower) and 2 (Rearrange)
PAPER_SETTINGS: dict[str, list[Any]] = {
    "BimanualStackTower-v0": [
        "1->1",
        "2->2",
        "3->3",
        "2->3",
        "3->4",
        {"label": "2->4 (2 towers)", "train": 2, "test": 4, "env_kwargs": {"n_towers": 2}},
    ],
    "BimanualRearrange-v0": ["1->1", "2->2", "3->3", "2->3", "3->4", "2->4", "3->8"],
}


@dataclasses.dataclass(frozen=True)
class Setting:
    """A column: models trained with ``train`` objects evaluated with ``test`` objects (and ``env_kwargs``)."""

    train: int
    test: int
    label: str = ""
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)

    @classmethod
    def parse(cls, spec: str | dict[str, Any]) -> Setting:
        """From ``"a->b"`` or a dict with ``train``, ``test`` and optional ``label`` / ``env_kwargs``."""
        if isinstance(spec, str):
            train, arrow, test = spec.partition("->")
            if not arrow:
                raise ValueError(f"a setting is 'a->b', got {spec!r}")
            spec = {"train": int(train), "test": int(test)}
        setting = cls(**spec)
        if not setting.label:
            label = str(setting.train) if setting.train == setting.test else f"{setting.train}->{setting.test}"
            setting = dataclasses.replace(setting, label=label)
        return setting


def curriculum_models(run: str | Path) -> dict[int, str]:
    """Object count -> final model of each completed stage of a :mod:`sb3_dair.curriculum` output folder."""
    run = Path(run)
    if not (run / "curriculum.json").is_file():
        raise FileNotFoundError(f"{run} is not a curriculum output (no curriculum.json)")
    models = {}
    for metrics_path in sorted(run.glob("*_*/metrics.json")):
        metrics = json.loads(metrics_path.read_text())
        models[int(metrics["n_objects"])] = str(metrics_path.parent / Path(metrics["model"]).name)
    return models


def method_models(method: dict[str, Any], base: Path) -> dict[int, list[str]]:
    """Trained object count -> model paths (one per seed) of a manifest method (``models`` and / or ``runs``)."""
    models: dict[int, list[str]] = {
        int(count): [str(base / p) for p in paths] for count, paths in method.get("models", {}).items()
    }
    for run in method.get("runs", []):
        for count, path in curriculum_models(base / run).items():
            models.setdefault(count, []).append(path)
    unknown = set(method) - {"models", "runs"}
    if unknown:
        raise ValueError(f"unknown method key(s) {sorted(unknown)}: use 'models' and / or 'runs'")
    return models


def evaluate_cell(paths: Sequence[str], env: gym.Env, episodes: int, seed: int) -> dict[str, Any] | None:
    """Success of each model on ``env`` aggregated over models (seeds); ``None`` when a model cannot run there."""
    summaries, successes = [], []
    for path in paths:
        try:
            model, _, _ = load_model(path, env)
        except ValueError:  # a fixed-input model on another object count
            return None
        summary = evaluate_bimanual(model, env, n_episodes=episodes, seed=seed)
        summaries.append(summary)
        successes.append(float(summary["success_rate"]))
    return {**aggregate(summaries), "per_seed": successes}


def generalization_table(manifest: dict[str, Any], base: str | Path = ".") -> list[dict[str, Any]]:
    """Evaluate every method in every setting of a manifest (see the module docstring); one row per cell.

    :param manifest: the parsed manifest
    :param base: folder that relative model paths are resolved against
    :return: rows with ``method``, ``setting``, ``train_objects``, ``test_objects``, ``success_mean``,
        ``success_std``, ``seeds`` and ``per_seed`` (``success_*`` are ``None`` for ``n/a`` cells)
    """
    env_id = manifest["env"]
    settings = [Setting.parse(spec) for spec in manifest.get("settings") or PAPER_SETTINGS.get(env_id, [])]
    if not settings:
        raise ValueError(f"no settings for {env_id}: give 'settings' in the manifest")
    episodes, seed = int(manifest.get("episodes", 50)), int(manifest.get("seed", 0))
    rows = []
    for name, method in manifest["methods"].items():
        models = method_models(method, Path(base))
        for setting in settings:
            cell = None
            if models.get(setting.train):
                env_kwargs = {**manifest.get("env_kwargs", {}), **setting.env_kwargs, "n_objects": setting.test}
                env = gym.make(env_id, **env_kwargs)
                cell = evaluate_cell(models[setting.train], env, episodes, seed)
                env.close()
            rows.append(
                {
                    "method": name,
                    "setting": setting.label,
                    "train_objects": setting.train,
                    "test_objects": setting.test,
                    "success_mean": None if cell is None else cell["success_rate"],
                    "success_std": None if cell is None else cell["success_rate_std"],
                    "seeds": 0 if cell is None else cell["runs"],
                    "per_seed": [] if cell is None else cell["per_seed"],
                }
            )
    return rows


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Methods as rows, settings as columns, ``mean ± std`` success in percent."""
    settings = list(dict.fromkeys(row["setting"] for row in rows))
    methods = list(dict.fromkeys(row["method"] for row in rows))
    cells = {(row["method"], row["setting"]): row for row in rows}
    lines = ["| Method | " + " | ".join(settings) + " |", "|---|" + "---:|" * len(settings)]
    for method in methods:
        values = []
        for setting in settings:
            row = cells[(method, setting)]
            mean = row["success_mean"]
            values.append("n/a" if mean is None else f"{100 * mean:.1f} ± {100 * row['success_std']:.1f}")
        lines.append(f"| {method} | " + " | ".join(values) + " |")
    return "\n".join(lines) + "\n"


def write_table(rows: Sequence[dict[str, Any]], prefix: str | Path) -> tuple[Path, Path]:
    """Write ``prefix.md`` and ``prefix.csv`` (one line per cell, success as a fraction, per-seed values)."""
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    markdown, table = prefix.with_suffix(".md"), prefix.with_suffix(".csv")
    markdown.write_text(to_markdown(rows))
    with open(table, "w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "per_seed": " ".join(f"{value:.4f}" for value in row["per_seed"])})
    return markdown, table


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("manifest", help="YAML manifest of methods, models and settings")
    parser.add_argument("-o", "--output", default="generalization", help="output prefix (writes .md and .csv)")
    parser.add_argument("--episodes", type=int, help="override the manifest's evaluation episodes")
    parser.add_argument("--num-threads", type=int, default=-1, help="torch threads (-1: torch's default)")
    args = parser.parse_args(argv)
    if args.num_threads > 0:
        import torch

        torch.set_num_threads(args.num_threads)
    manifest = read_yaml(args.manifest)
    if args.episodes is not None:
        manifest["episodes"] = args.episodes
    rows = generalization_table(manifest, base=Path(args.manifest).parent)
    markdown, table = write_table(rows, args.output)
    print(to_markdown(rows))
    print(f"wrote {markdown} and {table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
