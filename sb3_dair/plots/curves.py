"""Learning curves as in the paper's Figures 4-5: a criterion against env steps, mean and spread across seeds, one
line per method, from SB3 ``progress.csv`` files (``eval/...`` or ``rollout/...`` columns) or ``Monitor`` logs.

A run is given as ``[METHOD=]PATH``; ``PATH`` is a ``progress.csv``, a ``*monitor.csv`` or a run directory holding
either (``progress.csv`` preferred). Without ``METHOD=``, the method is the name of the run directory's parent
(``runs/dair/seed0`` -> ``dair``). Runs of one method are its seeds.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from bimanual_gym.metrics import CRITERIA

#: y-axis labels of the criteria
LABELS = {
    "success_rate": "success rate",
    "domination_rate": "domination rate",
    "conflict_rate": "conflict rate",
    "contact_rate": "arm-arm contact rate",
    "finish_steps": "finish steps",
}
STEPS_COLUMN = "time/total_timesteps"


def _finite(value: str) -> float | None:
    try:
        number = float(value)
    except ValueError:
        return None
    return number if np.isfinite(number) else None


def _read_progress(path: Path, metrics: Sequence[str], source: str) -> dict[str, np.ndarray]:
    with open(path, newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows or STEPS_COLUMN not in rows[0]:
        raise ValueError(f"{path} is not an SB3 progress.csv (no {STEPS_COLUMN!r} column)")
    sources = ("eval", "rollout") if source == "auto" else (source,)
    prefix = next((p for p in sources if any(f"{p}/{m}" in rows[0] for m in metrics)), None)
    if prefix is None:
        raise ValueError(f"{path} has none of the columns {[f'{s}/{m}' for s in sources for m in metrics]}")
    run: dict[str, np.ndarray] = {}
    for metric in metrics:
        points = [(_finite(row[STEPS_COLUMN]), _finite(row.get(f"{prefix}/{metric}") or "")) for row in rows]
        points = [(x, y) for x, y in points if x is not None and y is not None]
        run[metric] = np.array(points, dtype=float).reshape(-1, 2)
    return run


def _read_monitor(paths: Sequence[Path], metrics: Sequence[str], window: int) -> dict[str, np.ndarray]:
    episodes: list[tuple[float, float, float]] = []  # (wall time, length, success)
    for path in paths:
        with open(path, newline="") as file:
            header = file.readline()
            if not header.startswith("#") or not isinstance(json.loads(header[1:]), dict):
                raise ValueError(f"{path} is not a Monitor log (no '#{{...}}' header line)")
            for row in csv.DictReader(file):
                if "is_success" not in row:
                    raise ValueError(f"{path} has no is_success column: Monitor(info_keywords=('is_success',))")
                episodes.append((float(row["t"]), float(row["l"]), float(row["is_success"])))
    episodes.sort()
    steps = np.cumsum([length for _, length, _ in episodes])
    success = np.array([s for _, _, s in episodes])
    smoothed = np.convolve(success, np.ones(window), "full")[: len(success)] / np.minimum(
        np.arange(1, len(success) + 1), window
    )
    run = {metric: np.empty((0, 2)) for metric in metrics}
    if "success_rate" in run:
        run["success_rate"] = np.stack([steps, smoothed], axis=1)
    return run


def load_run(
    path: str | os.PathLike, metrics: Sequence[str] = CRITERIA, source: str = "auto", window: int = 100
) -> dict[str, np.ndarray]:
    """One run's curves: ``metric -> (K, 2)`` array of ``(env steps, value)`` points (empty where not logged).

    :param path: a ``progress.csv``, a monitor CSV, or a directory holding one (or several ``*monitor.csv``)
    :param metrics: the criteria (see :data:`bimanual_gym.metrics.CRITERIA`)
    :param source: ``"eval"``, ``"rollout"`` or ``"auto"`` (``eval/`` columns when logged, else ``rollout/``)
    :param window: episodes averaged into the success rate of a Monitor log (SB3's ``stats_window_size``)
    """
    if source not in ("auto", "eval", "rollout"):
        raise ValueError(f"source must be 'auto', 'eval' or 'rollout', got {source!r}")
    path = Path(path)
    if path.is_dir():
        if (path / "progress.csv").is_file():
            return _read_progress(path / "progress.csv", metrics, source)
        monitors = sorted(path.glob("*monitor.csv"))
        if not monitors:
            raise FileNotFoundError(f"{path} holds neither a progress.csv nor a *monitor.csv")
        return _read_monitor(monitors, metrics, window)
    if not path.is_file():
        raise FileNotFoundError(f"run log not found: {path}")
    if path.name.endswith("monitor.csv"):
        return _read_monitor([path], metrics, window)
    return _read_progress(path, metrics, source)


def parse_run_specs(specs: Sequence[str]) -> dict[str, list[Path]]:
    """``[METHOD=]PATH`` strings -> ``{method: [paths of its seeds]}``, in the order given."""
    methods: dict[str, list[Path]] = {}
    for spec in specs:
        method, sep, path_text = spec.partition("=")
        if not sep:
            path_text = spec
            path = Path(spec)
            method = (path if path.is_dir() else path.parent).resolve().parent.name
        methods.setdefault(method, []).append(Path(path_text))
    return methods


def mean_curve(curves: Sequence[np.ndarray], n_points: int = 100) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeds' curves interpolated on a common step grid (up to the shortest run): ``(steps, mean, std)``."""
    curves = [c for c in curves if len(c)]
    if not curves:
        return np.empty(0), np.empty(0), np.empty(0)
    start = max(c[0, 0] for c in curves)
    stop = min(c[-1, 0] for c in curves)
    grid = np.linspace(start, stop, n_points) if stop > start else np.array([stop])
    values = np.stack([np.interp(grid, c[:, 0], c[:, 1]) for c in curves])
    return grid, values.mean(axis=0), values.std(axis=0)


def plot_learning_curves(
    runs: dict[str, list[dict[str, np.ndarray]]],
    path: str | os.PathLike | None = None,
    metrics: Sequence[str] = ("success_rate", "domination_rate", "conflict_rate", "finish_steps"),
    title: str | None = None,
) -> Figure:
    """One panel per criterion, one line per method (mean over its seeds, shaded +- one standard deviation).

    :param runs: ``{method: [load_run(...) of each seed]}``
    :param path: PNG file to write (``None``: only return the figure)
    :param metrics: criteria to plot, one panel each
    :param title: figure title
    """
    if not runs:
        raise ValueError("no runs to plot")
    figure = Figure(figsize=(4.0 * len(metrics), 3.2), layout="constrained")
    axes = figure.subplots(1, len(metrics), squeeze=False)[0]
    plotted = False
    for ax, metric in zip(axes, metrics, strict=True):
        for color, (method, seeds) in enumerate(runs.items()):
            steps, mean, std = mean_curve([seed.get(metric, np.empty((0, 2))) for seed in seeds])
            if len(steps) == 0:
                continue
            plotted = True
            line = ax.plot(steps, mean, color=f"C{color}", label=f"{method} ({len(seeds)} seeds)")[0]
            ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.25, linewidth=0)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(LABELS.get(metric, metric))
        ax.grid(alpha=0.3)
    if not plotted:
        raise ValueError(f"none of the runs logged any of {list(metrics)}")
    axes[0].legend(fontsize=8)
    if title:
        figure.suptitle(title)
    if path is not None:
        figure.savefig(path, dpi=100)
    return figure
