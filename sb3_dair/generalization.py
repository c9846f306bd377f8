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

Models, full or slim (policy-only) files, are loaded with :func:`sb3_dair.evaluation.load_model`: DAIR / Attention
models run on another object count (:func:`sb3_dair.transfer`); fixed-input models (SAC+MLP, MADDPG+MLP) only on
their own, other cells are ``n/a``.
No pickle of a model file is read unless ``--trust-model``; a model that records another task is refused unless
``--allow-other-task``. The whole manifest (keys, types, every model file) is checked before the first episode, and
the table files are rewritten after every cell, so an interrupted run keeps the cells it finished.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

import bimanual_gym
from bimanual_gym.metrics import aggregate
from sb3_dair.evaluation import evaluate_bimanual, load_model
from sb3_dair.tools.algorithms import ALGORITHMS
from sb3_dair.tools.config_files import read_yaml
from sb3_dair.tools.files import atomic_write_text
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.options import add_threads_arg, add_trust_args, parse_env_kwargs, set_threads
from sb3_dair.tools.tables import frame
from sb3_dair.tools.tables import to_markdown as to_table_markdown
from sb3_dair.tools.tables import write_table as write_frame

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
            try:
                spec = {"train": int(train), "test": int(test)}
            except ValueError:
                raise ValueError(f"a setting is 'a->b' with whole numbers, got {spec!r}") from None
        if not isinstance(spec, dict) or set(spec) - {"train", "test", "label", "env_kwargs"}:
            raise ValueError(f"a setting is 'a->b' or a dict with train, test, label, env_kwargs; got {spec!r}")
        setting = cls(**spec)
        _whole(setting.train, "setting train")
        _whole(setting.test, "setting test")
        if not setting.label:
            label = str(setting.train) if setting.train == setting.test else f"{setting.train}->{setting.test}"
            setting = dataclasses.replace(setting, label=label)
        return setting


#: the keys a manifest may have
MANIFEST_KEYS = frozenset({"env", "env_kwargs", "episodes", "seed", "settings", "methods"})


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
    if not isinstance(method, dict):
        raise ValueError(f"a method is a mapping with 'models' and / or 'runs', got {method!r}")
    unknown = set(method) - {"models", "runs"}
    if unknown:
        raise ValueError(f"unknown method key(s) {sorted(unknown)}: use 'models' and / or 'runs'")
    models: dict[int, list[str]] = {}
    for count, paths in (method.get("models") or {}).items():
        if isinstance(paths, str):
            paths = [paths]
        models[_whole(count, "models key (trained object count)")] = [str(base / path) for path in paths]
    for run in method.get("runs") or []:
        for count, path in curriculum_models(base / run).items():
            models.setdefault(count, []).append(path)
    return models


def _whole(value: Any, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class Manifest:
    """A checked manifest: every key known, every value of the right type, every model file present and readable."""

    env: str
    settings: tuple[Setting, ...]
    models: dict[str, dict[int, list[str]]]
    env_kwargs: dict[str, Any]
    episodes: int
    seed: int


def check_manifest(manifest: Any, base: str | Path = ".") -> Manifest:
    """Validate a whole manifest before any evaluation (see the module docstring for its keys).

    :raises ValueError: unknown keys, missing ``env`` / ``methods``, bad types, unknown env, unreadable model files
    :raises FileNotFoundError: a model file or curriculum folder that does not exist
    """
    if not isinstance(manifest, dict):
        raise ValueError(f"a manifest is a mapping, got {type(manifest).__name__}")
    if unknown := set(manifest) - MANIFEST_KEYS:
        raise ValueError(f"unknown manifest key(s) {sorted(unknown)}; allowed: {sorted(MANIFEST_KEYS)}")
    for key in ("env", "methods"):
        if key not in manifest:
            raise ValueError(f"the manifest needs {key!r}")
    env_id = manifest["env"]
    if env_id not in bimanual_gym.ENV_IDS:
        raise ValueError(f"env {env_id!r} is not a bimanual_gym env; choose one of {bimanual_gym.ENV_IDS}")
    env_kwargs = manifest.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs must be a mapping, got {env_kwargs!r}")
    settings = tuple(Setting.parse(spec) for spec in manifest.get("settings") or PAPER_SETTINGS.get(env_id, []))
    if not settings:
        raise ValueError(f"no settings for {env_id}: give 'settings' in the manifest")
    if not isinstance(manifest["methods"], dict) or not manifest["methods"]:
        raise ValueError("methods must be a non-empty mapping of method name -> {models, runs}")
    models = {}
    for name, method in manifest["methods"].items():
        try:
            models[str(name)] = method_models(method, Path(base))
        except ValueError as error:
            raise ValueError(f"method {name!r}: {error}") from error
    for path in (path for method in models.values() for paths in method.values() for path in paths):
        ModelFile.open(path)  # missing, corrupt or unreadable files are found now, not when their cell comes
    return Manifest(
        env=env_id,
        settings=settings,
        models=models,
        env_kwargs=env_kwargs,
        episodes=_whole(manifest.get("episodes", 50), "episodes"),
        seed=_whole(manifest.get("seed", 0), "seed", minimum=0),
    )


def evaluate_cell(
    paths: Sequence[str], env: gym.Env, episodes: int, seed: int, **load_kwargs: Any
) -> dict[str, Any] | None:
    """Success of each model on ``env`` aggregated over models (seeds); ``None`` when a fixed-input model cannot run
    there (another object count). Every other problem (another task, an untrusted file) is an error.

    :param load_kwargs: ``trust_model`` / ``allow_other_task`` of :func:`sb3_dair.evaluation.load_model`
    """
    summaries, successes = [], []
    for path in paths:
        file = ModelFile.open(path)
        transferable = file.algo is not None and ALGORITHMS[file.algo].transfers_object_counts
        if file.observation_space != env.observation_space and not transferable:
            return None
        model, _, _ = load_model(file, env, **load_kwargs)
        summary = evaluate_bimanual(model, env, n_episodes=episodes, seed=seed)
        summaries.append(summary)
        successes.append(float(summary["success_rate"]))
    return {**aggregate(summaries), "per_seed": successes}


def generalization_table(
    manifest: dict[str, Any],
    base: str | Path = ".",
    on_cell: Callable[[list[dict[str, Any]]], None] | None = None,
    **load_kwargs: Any,
) -> list[dict[str, Any]]:
    """Evaluate every method in every setting of a manifest (see the module docstring); one row per cell.

    The whole manifest is checked first (:func:`check_manifest`).

    :param manifest: the parsed manifest
    :param base: folder that relative model paths are resolved against
    :param on_cell: called with the rows so far after each cell (e.g. to write the table as it fills)
    :param load_kwargs: ``trust_model`` / ``allow_other_task`` of :func:`sb3_dair.evaluation.load_model`
    :return: rows with ``method``, ``setting``, ``train_objects``, ``test_objects``, ``success_mean``,
        ``success_std``, ``seeds`` and ``per_seed`` (``success_*`` are ``None`` for ``n/a`` cells)
    """
    checked = check_manifest(manifest, base)
    rows: list[dict[str, Any]] = []
    for name, models in checked.models.items():
        for setting in checked.settings:
            cell = None
            if models.get(setting.train):
                env_kwargs = {**checked.env_kwargs, **setting.env_kwargs, "n_objects": setting.test}
                env = gym.make(checked.env, **env_kwargs)
                cell = evaluate_cell(models[setting.train], env, checked.episodes, checked.seed, **load_kwargs)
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
            if on_cell is not None:
                on_cell(rows)
    return rows


def to_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Methods as rows, settings as columns, ``mean ± std`` success in percent (``n/a``: cannot run there)."""
    cells = frame(rows)
    cells["cell"] = [
        None if mean is None or mean != mean else f"{100 * mean:.1f} ± {100 * std:.1f}"
        for mean, std in zip(cells["success_mean"], cells["success_std"], strict=True)
    ]
    table = cells.pivot(index="method", columns="setting", values="cell")
    table = table.reindex(index=list(dict.fromkeys(cells["method"])), columns=list(dict.fromkeys(cells["setting"])))
    table = table.astype(object).where(table.notna(), "n/a")
    table.index.name, table.columns.name = "Method", None
    return to_table_markdown(table, index=True)


def write_table(rows: Sequence[dict[str, Any]], prefix: str | Path) -> tuple[Path, Path]:
    """Write ``prefix.md`` and ``prefix.csv`` (one line per cell, success as a fraction, per-seed values)."""
    prefix = Path(prefix)
    markdown, csv_path = prefix.with_suffix(".md"), prefix.with_suffix(".csv")
    atomic_write_text(markdown, to_markdown(rows))
    per_cell = frame([{**row, "per_seed": " ".join(f"{value:.4f}" for value in row["per_seed"])} for row in rows])
    write_frame(per_cell, csv_path)
    return markdown, csv_path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("manifest", help="YAML manifest of methods, models and settings")
    parser.add_argument("-o", "--output", default="generalization", help="output prefix (writes .md and .csv)")
    parser.add_argument("--episodes", type=int, help="override the manifest's evaluation episodes")
    parser.add_argument(
        "--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="env arguments of every setting"
    )
    add_threads_arg(parser, default=-1)
    add_trust_args(parser)
    args = parser.parse_args(argv)
    try:
        set_threads(args)
        manifest = read_yaml(args.manifest)
        if args.episodes is not None:
            manifest["episodes"] = args.episodes
        if args.env_kwargs:
            manifest["env_kwargs"] = {**(manifest.get("env_kwargs") or {}), **parse_env_kwargs(args.env_kwargs)}
        rows = generalization_table(
            manifest,
            base=Path(args.manifest).parent,
            on_cell=lambda rows: write_table(rows, args.output),  # the table so far survives an interruption
            trust_model=args.trust_model,
            allow_other_task=args.allow_other_task,
        )
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    markdown, table = write_table(rows, args.output)
    print(to_markdown(rows))
    print(f"wrote {markdown} and {table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
