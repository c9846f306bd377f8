"""Command line of sb3_dair: ``python -m sb3_dair {evaluate,chance,heatmap,attention,video,curves,slim} ...``.

- ``evaluate MODEL [MODEL ...] --env ID``: deterministic episodes scored with the paper's criteria (success,
  domination, conflict, contact, finish steps), a table on stdout (mean +- std over episodes per model, and over models
  when several are given, e.g. seeds), ``--output`` JSON or CSV.
- ``chance --env ID [--policy random|zero]``: the same criteria for a policy that learns nothing (seeded uniform
  random actions, or no motion), on the same episodes: the chance level a model's scores are read against.
- ``heatmap MODEL --env ID --output PNG [--step K] [--title T]``: a DAIR model's attention at step ``K`` (paper
  Figure 6), or over the whole episode without ``--step``.
- ``attention MODEL [MODEL ...] --env ID [--episodes K] [--output FILE]``: statistics of the actor's attention over
  ``K`` deterministic episodes (the DAIR penalty's value, saturation, entropy, where the weight goes; see
  :mod:`sb3_dair.attention_stats`), one row per model, ``--output`` CSV, Markdown or JSON.
- ``video MODEL --env ID --output MP4|GIF [--attention]``: an offscreen-rendered rollout, optionally with attention
  bars.
- ``curves RUN [RUN ...] --output PNG``: learning curves from runs' ``progress.csv``, TensorBoard or monitor logs.
- ``slim MODEL [MODEL ...]``: convert full model zips to slim (policy-only) ones in place, each only once its slim copy
  is verified (the acting weights byte for byte, the data, the same actions); a refused file is left as it is
  (:mod:`sb3_dair.tools.slim_model`).

Models, full or slim zips, are loaded without running code from the zip (``--trust-model`` opts in to SB3's
pickles), with their run's VecNormalize statistics when they have some, and only onto the task they record
(``--allow-other-task`` overrides); ``--env-kwargs`` values are literals, never code (:mod:`sb3_dair.tools.args`).
``--num-threads`` sets torch's threads
(``--threads``: deprecated alias).

Errors in the inputs (missing or corrupt model files, a model that does not fit the env or was trained on another
task, unknown env ids, bad logs, unsafe values) print one ``error:`` line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from bimanual_gym.metrics import CRITERIA, DEFAULT_CONFLICT_DISTANCE, aggregate, summarize
from sb3_dair.reference_policies import REFERENCE_POLICIES
from sb3_dair.tools.algorithms import ALGORITHMS
from sb3_dair.tools.files import atomic_write_text
from sb3_dair.tools.options import add_threads_arg, add_trust_args, parse_env_kwargs, set_threads
from sb3_dair.tools.tables import TABLE_SUFFIXES, frame, json_safe, to_text, write_table
from sb3_dair.validation import non_negative_int, positive_float, positive_int

#: table columns: (summary key, header, scale) -- rates are shown in percent as in the paper's tables
TABLE_COLUMNS = (
    ("success_rate", "success %", 100.0),
    ("domination_rate", "domination %", 100.0),
    ("conflict_rate", "conflict %", 100.0),
    ("contact_rate", "contact %", 100.0),
    ("finish_steps", "finish steps", 1.0),
    ("goals_reached", "goals reached %", 100.0),
)


def make_env(env_id: str, env_kwargs: dict[str, Any], **extra: Any):
    import gymnasium as gym

    import bimanual_gym  # noqa: F401  (registers the ids)

    try:
        return gym.make(env_id, **{**env_kwargs, **extra})
    except gym.error.Error as error:
        raise ValueError(f"cannot make env {env_id!r}: {error}") from error
    except TypeError as error:
        raise ValueError(f"bad --env-kwargs for {env_id!r}: {error}") from error


def _cell(summary: dict[str, Any], key: str, scale: float) -> str:
    mean, std = summary[key], summary[f"{key}_std"]
    return "-" if not math.isfinite(mean) else f"{scale * mean:.1f} +- {scale * std:.1f}"


def _by_region_cell(summary: dict[str, Any]) -> str:
    shares = summary.get("goals_reached_by_region")
    return "-" if shares is None else " / ".join(f"{100.0 * share:.0f}" for share in shares)


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A plain-text table of evaluation rows (each a summary plus ``model`` and ``algo``); ``by region %`` lists
    each region's goals-reached share in region order (see :func:`task_regions`)."""
    table = frame(
        [
            {
                "model": str(row["model"]),
                "algo": str(row["algo"]),
                **{title: _cell(row, key, scale) for key, title, scale in TABLE_COLUMNS},
                "by region %": _by_region_cell(row),
                "untouched": row["untouched_episodes"],
                "episodes": row["episodes"],
            }
            for row in rows
        ]
    )
    return to_text(table)


def task_regions(env: Any) -> dict[str, list]:
    """The env's task regions in goal order: ``regions`` (names) and ``required_regions`` (whether success needs
    the region at its goal; a helper region such as a door only counts in the informative reward)."""
    task = env.unwrapped.task
    return {"regions": [region.name for region in task.regions], "required_regions": task.required_regions.tolist()}


def _csv_row(row: dict[str, Any], regions: Sequence[str]) -> dict[str, Any]:
    """A summary row without its episodes, the per-region lists as one column per region."""
    flat = {k: v for k, v in row.items() if k not in ("episode_metrics", *_BY_REGION)}
    for key in _BY_REGION:
        shares = row.get(key)
        for name, share in zip(regions, shares if shares is not None else [None] * len(regions), strict=True):
            flat[key.replace("_by_region", f"_{name}")] = share
    return flat


#: the per-region keys of a summary (lists, in region order)
_BY_REGION = ("goals_reached_by_region", "goals_reached_by_region_std")


def write_results(path: Path, result: dict[str, Any]) -> None:
    """JSON: everything (settings, per-model summaries and episodes, aggregate; NaN as null). CSV: one row per model,
    plus an ``all`` row across models when there are several, with a ``goals_reached_<region>`` column per region."""
    if path.suffix.lower() == ".json":
        atomic_write_text(path, json.dumps(json_safe(result), indent=2) + "\n")
        return
    rows = [_csv_row(row, result["regions"]) for row in result["models"]]
    if result.get("aggregate"):
        rows.append(_csv_row(result["aggregate"], result["regions"]))
    write_table(frame(rows), path)


def cmd_evaluate(args: argparse.Namespace) -> int:
    from sb3_dair.evaluation import load_model

    env_kwargs, env = _scoring_env(args)
    loaded = [load_model(path, env, args.algo, **_trust(args)) for path in args.models]  # all checked first
    models = [_evaluate_model(args, env, path, *model) for path, model in zip(args.models, loaded, strict=True)]
    result = _evaluation_result(args, env_kwargs, models, task_regions(env))
    _report(args, result, f"{args.episodes} deterministic episodes per model")
    env.close()
    return 0


def cmd_chance(args: argparse.Namespace) -> int:
    from sb3_dair.reference_policies import ReferencePolicy

    env_kwargs, env = _scoring_env(args)
    rows = [
        _evaluate_model(
            args, env, f"{args.policy} actions (seed {seed})", ReferencePolicy(env.action_space, args.policy, seed),
            args.policy, False,
        )
        for seed in args.action_seeds
    ]  # fmt: skip
    result = {
        **_evaluation_result(args, env_kwargs, rows, task_regions(env), "action seeds"),
        "policy": args.policy,
        "action_seeds": args.action_seeds,
    }
    _report(args, result, f"{args.episodes} episodes of {args.policy} actions")
    env.close()
    return 0


def _scoring_env(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """The ``--env-kwargs`` and the env that ``evaluate`` and ``chance`` score on, after checking ``--output``."""
    if args.output is not None and args.output.suffix.lower() not in (".json", ".csv"):
        raise ValueError(f"--output must end with .json or .csv, got {args.output.name!r}")
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    return env_kwargs, make_env(args.env, env_kwargs)


def _report(args: argparse.Namespace, result: dict[str, Any], episodes: str) -> None:
    """Print the table of ``result`` (its rows and aggregate) and write ``--output``."""
    print(f"{args.env} {result['env_kwargs'] or ''}: {episodes}, seeds from {args.seed}")
    regions = zip(result["regions"], result["required_regions"], strict=True)
    names = [name if required else f"{name} (helper)" for name, required in regions]
    print(f"goals reached by region: {' / '.join(names)}")
    print(format_table([*result["models"], *([result["aggregate"]] if result["aggregate"] else [])]))
    if args.output is not None:
        write_results(args.output, result)
        print(f"wrote {args.output}")


def _evaluate_model(
    args: argparse.Namespace, env: Any, path: str, model: Any, algo: str, transferred: bool
) -> dict[str, Any]:
    """One model's summary row and its episodes (``episode_metrics``)."""
    from sb3_dair.evaluation import evaluate_episodes

    episodes = evaluate_episodes(
        model,
        env,
        args.episodes,
        args.seed,
        conflict_distance=args.conflict_distance,
        progress_bar=not args.no_progress,
        description=Path(path).name,
    )
    row = {"model": str(path), "algo": algo, "transferred": transferred, **summarize(episodes)}
    return {**row, "episode_metrics": [asdict(e) for e in episodes]}


def _evaluation_result(
    args: argparse.Namespace,
    env_kwargs: dict[str, Any],
    models: list[dict[str, Any]],
    regions: dict[str, list],
    unit: str = "models",
) -> dict[str, Any]:
    """What ``--output`` records: the settings, the task's regions (:func:`task_regions`), every model's row and,
    for several models, their aggregate (labelled ``all (K <unit>)``)."""
    aggregated = None
    if len(models) > 1:
        algos = "/".join(sorted({m["algo"] for m in models}))
        aggregated = {"model": f"all ({len(models)} {unit})", "algo": algos, **aggregate(models)}
    return {
        "env": args.env,
        "env_kwargs": env_kwargs,
        "episodes": args.episodes,
        "seed": args.seed,
        "conflict_distance": args.conflict_distance,
        **regions,
        "models": models,
        "aggregate": aggregated,
    }


def _require_attention(path: str, model: Any, algo: str) -> None:
    from sb3_dair.evaluation import has_attention

    if not has_attention(model):
        raise ValueError(f"{path} is a {algo} model without attention; attention needs a DAIR / Attention model")


def _attention_episode(args: argparse.Namespace, **env_extra: Any):
    from sb3_dair.evaluation import load_model, run_episode

    env = make_env(args.env, parse_env_kwargs(args.env_kwargs), **env_extra)
    model, algo, _ = load_model(args.model, env, args.algo, **_trust(args))
    want_attention = getattr(args, "attention", True)
    if want_attention:
        _require_attention(args.model, model, algo)
    episode = run_episode(model, env, args.seed, attention=want_attention, render=bool(env_extra))
    env.close()
    return episode


def default_heatmap_title(model: str | os.PathLike, env_id: str, seed: int) -> str:
    """A title naming the run: saved models are usually all called ``model.zip``, so the stem alone says nothing.

    :param model: path of the model zip
    :param env_id: env the episode ran on
    :param seed: env seed of the episode
    :return: e.g. ``"push_door/dair/seed0/model, BimanualPointPushDoor-v0, env seed 100000"``
    """
    parts = Path(model).with_suffix("").parts[-4:]
    return f"{'/'.join(parts)}, {env_id}, env seed {seed}"


def cmd_attention(args: argparse.Namespace) -> int:
    from sb3_dair.attention_stats import ATTENTION_STATISTICS, attention_over_episodes
    from sb3_dair.evaluation import load_model

    if args.output is not None and args.output.suffix.lower() not in TABLE_SUFFIXES:
        raise ValueError(f"--output must end with one of {TABLE_SUFFIXES}, got {args.output.name!r}")
    env = make_env(args.env, parse_env_kwargs(args.env_kwargs))
    loaded = [load_model(path, env, args.algo, **_trust(args)) for path in args.models]  # all checked first
    for path, (model, algo, _) in zip(args.models, loaded, strict=True):
        _require_attention(path, model, algo)
    rows = [
        {"model": str(path), "algo": algo, **attention_over_episodes(model, env, args.episodes, args.seed)}
        for path, (model, algo, _) in zip(args.models, loaded, strict=True)
    ]
    env.close()
    table = frame(rows, ["model", "algo", *ATTENTION_STATISTICS, "episodes", "steps"])
    print(f"{args.env}: actor attention over {args.episodes} deterministic episodes per model, seeds from {args.seed}")
    print(to_text(table.round(3)))
    if args.output is not None:
        write_table(table, args.output)
        print(f"wrote {args.output}")
    return 0


def cmd_heatmap(args: argparse.Namespace) -> int:
    from sb3_dair.plots import plot_attention_episode, plot_attention_step

    episode = _attention_episode(args)
    attention = episode.attention
    assert attention is not None
    name = args.title if args.title is not None else default_heatmap_title(args.model, args.env, args.seed)
    if args.step is None:
        plot_attention_episode(attention, args.output, title=name)
    else:
        if not 0 <= args.step < len(attention):
            raise ValueError(f"--step must be in [0, {len(attention) - 1}] (episode of {len(attention)} steps)")
        plot_attention_step(attention[args.step], args.output, title=f"{name}, step {args.step}")
    print(f"wrote {args.output}")
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    from sb3_dair.plots import overlay_attention, write_video

    if args.output.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"--output must end with .mp4 or .gif, got {args.output.name!r}")
    episode = _attention_episode(args, render_mode="rgb_array", width=args.width, height=args.height)
    frames = episode.frames if episode.attention is None else overlay_attention(episode.frames, episode.attention)
    write_video(frames, args.output, fps=args.fps)
    print(f"wrote {args.output} ({len(frames)} frames)")
    return 0


def cmd_curves(args: argparse.Namespace) -> int:
    from sb3_dair.plots import load_run, parse_run_specs, plot_learning_curves

    runs = {
        method: [load_run(path, args.metrics, args.source, args.window) for path in paths]
        for method, paths in parse_run_specs(args.runs).items()
    }
    plot_learning_curves(runs, args.output, args.metrics, title=args.title)
    print(f"wrote {args.output} ({', '.join(f'{m}: {len(s)} seeds' for m, s in runs.items())})")
    return 0


def cmd_slim(args: argparse.Namespace) -> int:
    from sb3_dair.tools.slim_model import SlimConversionError, convert_file

    before = after = refused = 0
    for path in args.models:
        try:
            done = convert_file(path)
        except (SlimConversionError, FileNotFoundError, ValueError) as error:
            print(f"error: {error} (left unchanged)", file=sys.stderr)
            refused += 1
            continue
        before, after = before + done.before, after + done.after
        what = "already slim" if done.already_slim else f"{done.before:,} -> {done.after:,} bytes, verified"
        print(f"{done.path}: {what}")
    print(f"{len(args.models) - refused} file(s) slim: {before:,} -> {after:,} bytes; {refused} refused")
    return 2 if refused else 0


def _trust(args: argparse.Namespace) -> dict[str, bool]:
    return {"trust_model": args.trust_model, "allow_other_task": args.allow_other_task}


def _add_model_args(parser: argparse.ArgumentParser, several: bool = False) -> None:
    if several:
        parser.add_argument("models", nargs="+", metavar="MODEL", help="saved model zips (e.g. one per seed)")
    else:
        parser.add_argument("model", metavar="MODEL", help="saved model zip")
    _add_env_args(parser)
    parser.add_argument("--algo", default="auto", choices=["auto", *ALGORITHMS], help="default: read from the zip")
    add_trust_args(parser)


def _add_env_args(parser: argparse.ArgumentParser) -> None:
    """The env the episodes run on, and the seed of the first one."""
    parser.add_argument("--env", required=True, help="env id, e.g. BimanualRearrange-v0")
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="e.g. n_objects=3")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (episode k: seed + k)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m sb3_dair", description=__doc__.split("\n\n")[0])
    add_threads_arg(parser)
    commands = parser.add_subparsers(dest="command", required=True)

    evaluate = commands.add_parser("evaluate", help="score models with the paper's criteria")
    _add_model_args(evaluate, several=True)
    evaluate.add_argument("--episodes", type=positive_int, default=50)
    evaluate.add_argument("--conflict-distance", type=positive_float, default=DEFAULT_CONFLICT_DISTANCE, metavar="M")
    evaluate.add_argument("--output", type=Path, help="results file, .json or .csv")
    evaluate.add_argument("--no-progress", action="store_true", help="no progress bar")
    evaluate.set_defaults(func=cmd_evaluate)

    chance = commands.add_parser("chance", help="the criteria of random or zero actions: a task's chance level")
    chance.add_argument("--policy", choices=REFERENCE_POLICIES, default="random", help="uniform random or zero actions")
    chance.add_argument("--action-seeds", type=non_negative_int, nargs="+", default=[0], metavar="SEED",
                        help="seeds of the random actions, one row each (several: also their aggregate)")  # fmt: skip
    _add_env_args(chance)
    chance.add_argument("--episodes", type=positive_int, default=50)
    chance.add_argument("--conflict-distance", type=positive_float, default=DEFAULT_CONFLICT_DISTANCE, metavar="M")
    chance.add_argument("--output", type=Path, help="results file, .json or .csv")
    chance.add_argument("--no-progress", action="store_true", help="no progress bar")
    chance.set_defaults(func=cmd_chance)

    heatmap = commands.add_parser("heatmap", help="attention heatmap of a DAIR model (paper Figure 6)")
    _add_model_args(heatmap)
    heatmap.add_argument("--step", type=non_negative_int, help="step to show (0-based); default: the whole episode")
    heatmap.add_argument("--output", type=Path, required=True, help="PNG file")
    heatmap.add_argument("--title", help="figure title; default: the model's path, the env and the seed")
    heatmap.set_defaults(func=cmd_heatmap)

    attention = commands.add_parser("attention", help="attention statistics of DAIR / Attention models")
    _add_model_args(attention, several=True)
    attention.add_argument("--episodes", type=positive_int, default=10)
    attention.add_argument("--output", type=Path, help="table file, .csv, .md or .json")
    attention.set_defaults(func=cmd_attention)

    video = commands.add_parser("video", help="video of one deterministic rollout")
    _add_model_args(video)
    video.add_argument("--output", type=Path, required=True, help=".mp4 or .gif file")
    video.add_argument("--attention", action="store_true", help="draw the attention bars (DAIR models)")
    video.add_argument("--width", type=positive_int, default=320)
    video.add_argument("--height", type=positive_int, default=240)
    video.add_argument("--fps", type=positive_int, default=25)
    video.set_defaults(func=cmd_video)

    curves = commands.add_parser("curves", help="learning curves of several runs, one line per method")
    curves.add_argument("runs", nargs="+", metavar="[METHOD=]PATH", help="progress.csv, tfevents, monitor or run dir")
    curves.add_argument("--metrics", nargs="+", default=["success_rate", "domination_rate", "conflict_rate"])
    curves.add_argument("--source", default="auto", choices=["auto", "eval", "rollout"])
    curves.add_argument("--window", type=positive_int, default=100, help="episodes per success rate of monitor logs")
    curves.add_argument("--title")
    curves.add_argument("--output", type=Path, required=True, help="PNG file")
    curves.set_defaults(func=cmd_curves)

    slim = commands.add_parser("slim", help="convert full model zips to slim (policy-only) ones in place, verified")
    slim.add_argument("models", nargs="+", metavar="MODEL", help="model zips (a slim one is left as it is)")
    slim.set_defaults(func=cmd_slim)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if getattr(args, "metrics", None) is not None and (unknown := set(args.metrics) - set(CRITERIA)):
        print(f"error: unknown --metrics {sorted(unknown)}; choose from {list(CRITERIA)}", file=sys.stderr)
        return 2
    try:
        set_threads(args)
        return args.func(args)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
