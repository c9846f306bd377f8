"""One table and one learning-curve figure over several studies: the results summary of the README and of
docs/results.md.

``python -m sb3_dair.study report studies/cpu_repro.yaml studies/cpu_repro_extra_seeds.yaml --summary results/summary``
writes, besides each study's own report:

- ``summary.md``: per task and method, success, domination, conflict and finish steps of the final models as mean ±
  std over the seeds (the standard deviation with ``ddof=0``, as in every study's ``tables.md``), with the number of
  seeds and evaluation episodes;
- ``curves_<task>.png``: the learning curves of the first task, the pooled seeds of every method.

A task and method that several studies run (a study that adds seeds to another) are one cell, their runs pooled as
seeds, provided the runs' settings agree in everything but the seed; otherwise the summary is refused, since it would
average different experiments. Only finished runs enter it; the others are named under the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from io import BytesIO
from pathlib import Path
from typing import Any

import numpy as np

from sb3_dair.study.checkpoint import atomic_write_text
from sb3_dair.study.report import CURVE_METRICS, LABELS, _curve_arrays, collect
from sb3_dair.study.schema import Study, StudyError

SUMMARY_FILE = "summary.md"
SUMMARY_CRITERIA = ("success_rate", "domination_rate", "conflict_rate", "finish_steps")
#: the paper's names of the methods (Tables 1-3); a method not listed keeps its study name
METHOD_LABELS = {
    "dair": "DAIR",
    "attention": "Attention",
    "sac_mlp": "SAC+MLP (joint)",
    "per_agent_sac_mlp": "SAC+MLP (per agent)",
    "maddpg": "MADDPG+MLP",
}


def pooled_runs(studies: Sequence[Study], output_dirs: Sequence[Path]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """``(task, method) -> the runs of every study`` (rows of :func:`~sb3_dair.study.report.collect`), in the order
    of first appearance.

    :raises StudyError: when two studies run a task and method under settings that differ in more than the seed
    """
    cells: dict[tuple[str, str], list[dict[str, Any]]] = {}
    settings: dict[tuple[str, str], tuple[str, dict[str, Any]]] = {}
    for study, output_dir in zip(studies, output_dirs, strict=True):
        for run, row in zip(study.runs(), collect(study, output_dir), strict=True):
            key = (run.task.name, run.method.name)
            own = {name: value for name, value in run.settings().items() if name != "seed"}
            first = settings.setdefault(key, (study.name, own))
            if first[1] != own:
                raise StudyError(f"{key[0]}/{key[1]}: studies {first[0]} and {study.name} run it with other "
                                 "settings, so their runs are not seeds of one experiment")  # fmt: skip
            cells.setdefault(key, []).append(row)
    return cells


def mean_std(values: Sequence[float | None], digits: int) -> str:
    """``mean ± std`` of the defined values (``ddof=0``), ``-`` when none is defined."""
    defined = [float(value) for value in values if value is not None and np.isfinite(value)]
    if not defined:
        return "-"
    return f"{np.mean(defined):.{digits}f} ± {np.std(defined):.{digits}f}"


def summary_markdown(studies: Sequence[Study], cells: dict[tuple[str, str], list[dict[str, Any]]]) -> str:
    """The summary table with its caption (:data:`SUMMARY_FILE`)."""
    protocols = {(study.evaluation["episodes"], study.evaluation["seed"], study.evaluation["deterministic"])
                 for study in studies}  # fmt: skip
    if len(protocols) > 1:  # one caption states the protocol for every row
        raise StudyError(f"the studies evaluate with other protocols (episodes, seed, deterministic): {protocols}")
    evaluation = studies[0].evaluation
    header = ["task", "method", "seeds", *(LABELS[criterion] for criterion in SUMMARY_CRITERIA)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    left_out = []
    for (task, method), rows in cells.items():
        finished = [row for row in rows if row["status"] == "finished"]
        left_out += [f"{task}/{method}/seed{row['seed']} ({row['status']})" for row in rows if row not in finished]
        values = []
        for criterion in SUMMARY_CRITERIA:
            defined = [row["final"][criterion] for row in finished if row["final"][criterion] is not None]
            text = mean_std(defined, 1 if criterion == "finish_steps" else 2)
            # finish steps exist only for seeds with a success: say over how many when that is not all of them
            values.append(f"{text} ({len(defined)})" if defined and len(defined) < len(finished) else text)
        lines.append("| " + " | ".join([task, METHOD_LABELS.get(method, method), str(len(finished)), *values]) + " |")
    kind = "deterministic" if evaluation["deterministic"] else "stochastic"
    names = ", ".join(f"`{study.name}`" for study in studies)
    caption = (
        f"Mean ± std over seeds (population std, ddof=0) of each seed's final model, evaluated on "
        f"{evaluation['episodes']} {kind} episodes (env seeds {evaluation['seed']}+k, the same for every run); "
        "finish steps average the seeds with a success, their number in brackets where not all. "
        f"Studies: {names}."
    )
    lines += ["", caption]
    if left_out:
        lines += ["", "Not finished, left out: " + "; ".join(left_out) + "."]
    return "\n".join(lines) + "\n"


def plot_summary_curves(studies: Sequence[Study], cells: dict[tuple[str, str], list[dict[str, Any]]],
                        output_dir: Path) -> Path:  # fmt: skip
    """``curves_<task>.png`` of the first task: one line per method over its pooled finished runs."""
    from sb3_dair.plots.curves import plot_learning_curves

    task = next(iter(cells))[0]
    groups = {
        METHOD_LABELS.get(method, method): [_curve_arrays(row["curve"]) for row in rows if row["status"] == "finished"]
        for (name, method), rows in cells.items()
        if name == task
    }
    path = output_dir / f"curves_{task}.png"
    names = " + ".join(study.name for study in studies)
    figure = plot_learning_curves({label: runs for label, runs in groups.items() if runs}, None,
                                  metrics=CURVE_METRICS, title=f"{names}: {task}")  # fmt: skip
    buffer = BytesIO()
    figure.savefig(buffer, format="png", dpi=80)
    from PIL import Image

    # A 256-colour palette: the figure is committed beside the README, a third of the RGB file's size.
    Image.open(buffer).quantize(256).save(path, optimize=True)
    return path


def write_summary(studies: Sequence[Study], output_dirs: Sequence[str | Path | None], summary_dir: str | Path) -> dict:
    """Write :data:`SUMMARY_FILE` and the learning-curve figure into ``summary_dir``; returns their paths.

    :param studies: the studies, in the order of the table's rows
    :param output_dirs: each study's results folder (``None``: its ``output_dir``)
    :param summary_dir: the folder to write (created)
    """
    folders = [Path(folder or study.output_dir) for study, folder in zip(studies, output_dirs, strict=True)]
    cells = pooled_runs(studies, folders)
    summary_dir = Path(summary_dir)
    summary_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(summary_dir / SUMMARY_FILE, summary_markdown(studies, cells))
    curves = plot_summary_curves(studies, cells, summary_dir)
    print(f"[summary] {summary_dir / SUMMARY_FILE}, {curves}", flush=True)
    return {"summary": summary_dir / SUMMARY_FILE, "curves": curves}
