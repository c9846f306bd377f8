"""The study's tables and learning curves, from the per-run files (finished, failed, unfinished and missing runs all
listed).

Written into the output folder:

- ``tables.md``: per task, every criterion as mean +- std over the finished runs, a 95 % percentile-bootstrap
  confidence interval of the mean and the number of runs ``n`` that define it; the transfer table (trained on the
  task's object count, evaluated on others); failed, unfinished (with their checkpoint's step count and last
  learning-curve success) and missing runs named; the study's planned tests
  (:mod:`sb3_dair.study.planned_tests`), decided or waiting for their runs.
- ``summary.csv``: one row per run (status, final criteria, train time).
- ``curves_<task>.png``: success, domination and conflict of the periodic evaluations against env steps, mean over
  seeds with a +- one standard deviation band; unfinished runs' curves so far as lines of their own.

Runs with a warm resume (resumed on another machine from their slim checkpoint, the replay buffer refilled by the
policy: :mod:`sb3_dair.study.run`) are marked: their method's name with a dagger in the tables, a footnote under the
task's table saying which run resumed where, and a dotted vertical line at each warm resume's step on the curves.

The confidence interval resamples runs with replacement within each (task, method) cell: the stratified bootstrap of
rliable (Agarwal et al., 2021) for one task, computed with ``scipy.stats.bootstrap`` (rliable 1.2 does not import
with pandas 3 / arch 8 here). With 3 seeds it is wide and coarse: read it as such.
"""

from __future__ import annotations

import csv
import json
import math
from io import StringIO
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bimanual_gym.metrics import CRITERIA
from sb3_dair.study.checkpoint import atomic_write_text
from sb3_dair.study.planned_tests import PlannedTestResult, run_planned_tests
from sb3_dair.study.run import FAILED_FILE, RESULT_FILE, checkpoint_progress, is_finished
from sb3_dair.study.schema import Study
from sb3_dair.study.slim_checkpoint import SLIM_FILE

if TYPE_CHECKING:
    from matplotlib.figure import Figure

LABELS = {
    "success_rate": "success",
    "domination_rate": "domination",
    "conflict_rate": "conflict",
    "contact_rate": "robot-robot contact",
    "finish_steps": "finish steps",
}
BOOTSTRAP_RESAMPLES = 10_000
CURVE_METRICS = ("success_rate", "domination_rate", "conflict_rate")
#: the mark of a method whose finished runs include a warm resume
WARM_MARK = "†"
PLANNED_TEST_COLUMNS = ("test", "task", "hypothesis", "seeds", "runs finished", "U", "p", "smallest possible p",
                        "level", "outcome")  # fmt: skip


def collect(study: Study, output_dir: str | Path) -> list[dict[str, Any]]:
    """Every run of the grid: its ``result.json`` if made with the current settings, else its ``failed.json``, else
    ``{"status": "stale"}`` (a result of other settings), else its checkpoint's progress (``"unfinished"``, see
    :func:`~sb3_dair.study.run.checkpoint_progress`), else ``{"status": "missing"}``."""
    rows = []
    for run in study.runs():
        folder = run.directory(output_dir)
        base = {"task": run.task.name, "method": run.method.name, "seed": run.seed}
        if is_finished(run, output_dir):
            rows.append({**base, **json.loads((folder / RESULT_FILE).read_text())})
        elif (folder / FAILED_FILE).is_file():
            rows.append({**base, **json.loads((folder / FAILED_FILE).read_text())})
        elif (folder / RESULT_FILE).is_file():
            rows.append({**base, "status": "stale", "error": "result.json was made with other settings"})
        elif (progress := checkpoint_progress(run, output_dir)) is not None:
            rows.append({**base, **progress})
        else:
            rows.append({**base, "status": "missing"})
    return rows


def bootstrap_ci(values: list[float], seed: int = 0) -> tuple[float, float] | None:
    """95 % percentile-bootstrap confidence interval of the mean of ``values`` (``None`` for fewer than 2)."""
    if len(values) < 2:
        return None
    from scipy import stats

    result = stats.bootstrap(
        (np.asarray(values, dtype=float),), np.mean, confidence_level=0.95, method="percentile",
        n_resamples=BOOTSTRAP_RESAMPLES, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def cell(values: list[float | None], digits: int = 2) -> str:
    """``mean +- std [CI low, high] (n=k)`` of the defined values; the value alone for one run (a spread of one run
    is not a zero spread); ``-`` when none is defined."""
    defined = [float(v) for v in values if v is not None and math.isfinite(v)]
    if not defined:
        return "- (n=0)"
    if len(defined) == 1:
        return f"{defined[0]:.{digits}f} (n=1)"
    text = f"{np.mean(defined):.{digits}f} ± {np.std(defined):.{digits}f}"
    interval = bootstrap_ci(defined)
    if interval is not None:
        text += f" [{interval[0]:.{digits}f}, {interval[1]:.{digits}f}]"
    return f"{text} (n={len(defined)})"


def markdown_tables(study: Study, rows: list[dict[str, Any]]) -> str:
    lines = [f"# Study `{study.name}`", "",
             "Mean ± std over runs, [95 % bootstrap CI of the mean], (n = runs defining the criterion: domination "
             "needs a touched object, finish steps a success; one run: its value alone). Evaluation: "
             f"{study.evaluation['episodes']} {'deterministic' if study.evaluation['deterministic'] else 'stochastic'}"
             f" episodes per run, env seeds {study.evaluation['seed']}+k.", ""]  # fmt: skip
    for task in study.tasks.values():
        task_rows = [row for row in rows if row["task"] == task.name]
        env_id, _ = task.env()
        objects = f", {task.n_objects} objects" if task.n_objects else ""
        lines += [f"## {task.name} (`{env_id}`{objects}, {task.budget} env steps)", ""]
        header = ["method", "runs", *(LABELS[c] for c in CRITERIA), "train min"]
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        problems = []
        for method in study.methods.values():
            runs = [row for row in task_rows if row["method"] == method.name]
            finished = [row for row in runs if row["status"] == "finished"]
            problems += [_not_finished(method.name, row, task.budget) for row in runs if row["status"] != "finished"]
            counts = f"{len(finished)}/{len(runs)}"
            cells = [cell([row["final"][c] for row in finished], 1 if c == "finish_steps" else 2) for c in CRITERIA]
            minutes = cell([row["train_seconds"] / 60 for row in finished], 1)
            name = f"{method.name} {WARM_MARK}" if any(row.get("warm_resumes") for row in finished) else method.name
            lines.append("| " + " | ".join([name, counts, *cells, minutes]) + " |")
        lines.append("")
        if problems:
            lines += ["Runs not finished (not in the means above): " + "; ".join(problems) + ".", ""]
        warm = [_warm_resume_note(row, resume) for row in task_rows for resume in row.get("warm_resumes") or ()]
        if warm:
            lines += [f"{WARM_MARK} Warm resumes (no local checkpoint, e.g. a new machine: resumed from the slim "
                      "checkpoint with an empty replay buffer): " + "; ".join(warm) + ".", ""]  # fmt: skip
        if task.transfer_n_objects:
            lines += _transfer_table(study, task, task_rows)
    if study.planned_tests:
        lines += planned_tests_markdown(run_planned_tests(study, rows))
    return "\n".join(lines)


def _not_finished(method: str, row: dict[str, Any], budget: int) -> str:
    """``method seed k: status (why, or how far it got)`` for the list of runs left out of a table."""
    if row.get("error"):
        detail = row["error"]
    elif row["status"] == "unfinished":
        curve = row["curve"]
        last = f"; last learning-curve success {curve[-1]['success_rate']:.2f}" if curve else ""
        # Not which checkpoint (full or slim): only the slim one is committed, and the tables must read the same on
        # every machine; write_report prints which runs would resume warm here
        detail = f"checkpoint at {row['num_timesteps']} of {budget} env steps{last}"
    else:
        detail = ""
    return f"{method} seed {row['seed']}: {row['status']}" + (f" ({detail})" if detail else "")


def _warm_resume_note(row: dict[str, Any], resume: dict[str, Any]) -> str:
    """``method seed k (status) at S env steps, ...`` for the warm-resume footnote of a task's table."""
    refill = resume.get("refill_steps", 0)
    how = f"replay buffer refilled by the policy for {refill} env steps" if refill else "no training left"
    return f"{row['method']} seed {row['seed']} ({row['status']}) at {resume['step']} env steps, {how}"


def planned_tests_markdown(results: list[PlannedTestResult]) -> list[str]:
    """The planned tests' section of ``tables.md``: one row per test, then each decided test's values per run."""
    lines = [
        "## Planned tests",
        "",
        "Fixed in the study file before its runs. Exact one-sided Mann-Whitney U test, the run as the unit; a test is "
        "decided only when all of its planned runs have finished.",
        "",
        "| " + " | ".join(PLANNED_TEST_COLUMNS) + " |",
        "|" + "---|" * len(PLANNED_TEST_COLUMNS),
    ]
    values = []
    for result in results:
        test = result.test
        numbers = ["-", "-", "-"]
        if result.status == "decided":
            numbers = [f"{result.u_statistic:g}", f"{result.p_value:.3f}", f"{result.smallest_p:.3f}"]
            outcome = f"{'shown' if result.shown else 'not shown'} at level {test.level:g}"
            values.append(
                f"- `{test.name}`: {test.greater} {_listed(result.greater_values)}; {test.than} "
                f"{_listed(result.than_values)} (seeds {_listed(test.seeds)} in order)"
            )
        else:
            outcome = _waiting(result) if result.status == "waiting" else f"undecided: {result.reason}"
        task = test.task if test.evaluated_on is None else f"{test.task}, evaluated on {test.evaluated_on} object(s)"
        row = [f"`{test.name}`", task, f"{LABELS[test.metric]}: {test.greater} > {test.than}", _listed(test.seeds),
               f"{result.finished}/{result.planned}", *numbers, f"{test.level:g}", outcome]  # fmt: skip
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    if values:
        lines += ["Values per run:", "", *values, ""]
    return lines


def _waiting(result: PlannedTestResult) -> str:
    """A waiting test's outcome: whether its unfinished runs could still show it, and the best p they could give."""
    if result.best_reachable_p is None:
        return "waiting for its runs (too many outcomes of them to say whether it can still be shown)"
    reach = (
        "can still be shown" if result.can_still_be_shown else f"can no longer be shown at level {result.test.level:g}"
    )
    return f"waiting for its runs; {reach}: at best p = {result.best_reachable_p:.3f}"


def _listed(values: tuple[float, ...]) -> str:
    return ", ".join(f"{value:g}" for value in values)


def _transfer_table(study: Study, task: Any, task_rows: list[dict[str, Any]]) -> list[str]:
    counts = sorted({task.n_objects, *task.transfer_n_objects})
    lines = [
        f"### Transfer: success when trained on {task.n_objects} objects, evaluated with M objects",
        "",
        "| method | " + " | ".join(f"M = {n}" for n in counts) + " |",
        "|---|" + "---|" * len(counts),
    ]
    for method in study.methods.values():
        finished = [r for r in task_rows if r["method"] == method.name and r["status"] == "finished"]
        cells = []
        for n in counts:
            if n == task.n_objects:
                cells.append(cell([r["final"]["success_rate"] for r in finished]))
            elif not method.transferable:
                cells.append("n/a (input width fixed)")
            else:
                cells.append(cell([r["transfer"][str(n)]["success_rate"] for r in finished]))
        lines.append(f"| {method.name} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def summary_csv(rows: list[dict[str, Any]]) -> str:
    columns = ["task", "method", "seed", "status", "num_timesteps", "train_seconds", *CRITERIA, "untouched_episodes"]
    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({**row, **(row.get("final") or {})})
    return buffer.getvalue()


def plot_curves(study: Study, rows: list[dict[str, Any]], output_dir: Path) -> list[Path]:
    """One PNG per task with the periodic evaluations' curves (:func:`curve_groups`)."""
    from sb3_dair.plots.curves import plot_learning_curves

    paths = []
    for task in study.tasks.values():
        groups = curve_groups(study, rows, task.name)
        if groups:
            path = output_dir / f"curves_{task.name}.png"
            figure = plot_learning_curves(groups, None, metrics=CURVE_METRICS, title=f"{study.name}: {task.name}")
            _mark_warm_resumes(figure, list(groups), warm_resume_marks(study, rows, task.name))
            figure.savefig(path, dpi=100)
            paths.append(path)
    return paths


def _curve_runs(study: Study, rows: list[dict[str, Any]], task: str) -> dict[str, list[dict[str, Any]]]:
    """The runs under each line of a task's learning-curve plot: each method's finished runs under its name, its
    unfinished runs (their checkpoints' curves) as ``<method>, unfinished``; runs without a curve point left out."""
    groups = {}
    for method in study.methods.values():
        for status, label in (("finished", method.name), ("unfinished", f"{method.name}, unfinished")):
            runs = [
                row
                for row in rows
                if (row["task"], row["method"], row["status"]) == (task, method.name, status) and row.get("curve")
            ]
            if runs:
                groups[label] = runs
    return groups


def curve_groups(study: Study, rows: list[dict[str, Any]], task: str) -> dict[str, list[dict[str, np.ndarray]]]:
    """The lines of a task's learning-curve plot: ``label -> one curve per seed`` (see :func:`_curve_runs`), so
    that unfinished runs are never averaged with finished ones."""
    return {
        label: [_curve_arrays(row["curve"]) for row in runs] for label, runs in _curve_runs(study, rows, task).items()
    }


def warm_resume_marks(study: Study, rows: list[dict[str, Any]], task: str) -> dict[str, list[int]]:
    """``label -> env steps of its runs' warm resumes``, for the lines of :func:`curve_groups` that have any."""
    marks = {
        label: [resume["step"] for row in runs for resume in row.get("warm_resumes") or ()]
        for label, runs in _curve_runs(study, rows, task).items()
    }
    return {label: steps for label, steps in marks.items() if steps}


def _mark_warm_resumes(figure: Figure, labels: list[str], marks: dict[str, list[int]]) -> None:
    """A dotted vertical line in every panel at each warm resume, in its line's colour (``plot_learning_curves``
    colours the ``labels`` C0, C1, ... in order), and a legend entry for them."""
    if not marks:
        return
    from matplotlib.lines import Line2D

    for ax in figure.axes:
        for color, label in enumerate(labels):
            for step in marks.get(label, ()):
                ax.axvline(step, color=f"C{color}", linestyle=":", linewidth=1.2)
    handles, names = figure.axes[0].get_legend_handles_labels()
    proxy = Line2D([], [], color="grey", linestyle=":", linewidth=1.2)
    figure.axes[0].legend([*handles, proxy], [*names, f"warm resume {WARM_MARK}"], fontsize=8)


def _curve_arrays(curve: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """``metric -> (K, 2)`` array of ``(env steps, value)`` of a run's learning-curve points that define it."""
    return {
        metric: np.array(
            [(p["num_timesteps"], p[metric]) for p in curve if p[metric] is not None], dtype=float
        ).reshape(-1, 2)
        for metric in CURVE_METRICS
    }


def write_report(study: Study, output_dir: str | Path | None = None) -> dict[str, Any]:
    """Write ``tables.md``, ``summary.csv`` and the curve PNGs into the output folder; returns their paths."""
    output = Path(output_dir or study.output_dir)
    rows = collect(study, output)
    atomic_write_text(output / "tables.md", markdown_tables(study, rows))
    atomic_write_text(output / "summary.csv", summary_csv(rows))
    pngs = plot_curves(study, rows, output)
    warm = [f"{row['task']}/{row['method']}/seed{row['seed']}" for row in rows if row.get("checkpoint") == "slim"]
    if warm:
        print(f"[study {study.name}] no local checkpoint, would resume warm from {SLIM_FILE}: {', '.join(warm)}",
              flush=True)  # fmt: skip
    for result in run_planned_tests(study, rows):
        if result.status == "decided":
            verdict = f"p = {result.p_value:.3f}, {'shown' if result.shown else 'not shown'}"
        else:
            verdict = _waiting(result) if result.status == "waiting" else f"undecided ({result.reason})"
        print(f"[study {study.name}] planned test {result.test.name}: {verdict}", flush=True)
    print(f"[study {study.name}] report: {output / 'tables.md'}, {output / 'summary.csv'}, "
          f"{', '.join(str(p) for p in pngs) or 'no curves yet'}", flush=True)  # fmt: skip
    return {"tables": output / "tables.md", "summary": output / "summary.csv", "curves": pngs}
