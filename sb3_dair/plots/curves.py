"""Learning curves as in the paper's Figures 4-5: a criterion against env steps, mean and spread across seeds, one
line per method, from what SB3 writes during training: ``progress.csv`` (``eval/...`` or ``rollout/...`` columns),
TensorBoard event files (the same keys as scalars, ``tensorboard_log=...`` or rl_zoo3's ``-tb``) or ``Monitor`` logs.

A run is given as ``[METHOD=]PATH``; ``PATH`` is a ``progress.csv``, a TensorBoard event file, a ``*monitor.csv`` or a
run directory holding one of them (looked for in that order). Without ``METHOD=``, the method is the name of the run
directory's parent (``runs/dair/seed0`` -> ``dair``). Runs of one method are its seeds.

Monitor logs are read with SB3's :func:`~stable_baselines3.common.monitor.load_results` and
:func:`~stable_baselines3.common.results_plotter.ts2xy`, ``progress.csv`` with pandas and event files with
TensorBoard's ``EventAccumulator``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter
from stable_baselines3.common.monitor import Monitor, get_monitor_files, load_results
from stable_baselines3.common.results_plotter import X_TIMESTEPS, ts2xy

from bimanual_gym.metrics import CRITERIA

#: y-axis labels of the criteria
LABELS = {
    "success_rate": "success rate",
    "domination_rate": "domination rate",
    "conflict_rate": "conflict rate",
    "contact_rate": "arm-arm contact rate",
    "finish_steps": "finish steps",
}
#: the env-step column of SB3's progress.csv (TensorBoard scalars carry the step themselves)
STEPS_COLUMN = "time/total_timesteps"
#: TensorBoard event file names (``SummaryWriter``)
EVENTS_PREFIX = "events.out.tfevents."
SOURCES = ("auto", "eval", "rollout")


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """Every logged key of an SB3 ``progress.csv``: ``key -> (K, 2)`` array of ``(env steps, value)`` at the dumps
    that logged it."""
    try:
        frame = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as error:
        raise ValueError(f"{path} is not an SB3 progress.csv: {error}") from error
    numeric = frame.select_dtypes("number")
    if STEPS_COLUMN not in numeric.columns:
        raise ValueError(f"{path} is not an SB3 progress.csv (no numeric {STEPS_COLUMN!r} column)")
    return {key: numeric[[STEPS_COLUMN, key]].dropna().to_numpy(float) for key in numeric if key != STEPS_COLUMN}


def read_tensorboard(path: Path) -> dict[str, np.ndarray]:
    """Every scalar of a TensorBoard event file, or of all event files in a directory (a resumed run):
    ``tag -> (K, 2)`` array of ``(step, value)``; SB3 logs with the env steps as the step."""
    try:
        from tensorboard.backend.event_processing.event_accumulator import SCALARS, EventAccumulator
    except ImportError as error:
        raise ImportError(
            f"reading the TensorBoard events in {path} needs tensorboard (pip install sb3-dair[zoo])"
        ) from error
    accumulator = EventAccumulator(str(path), size_guidance={SCALARS: 0})  # 0: keep every point
    accumulator.Reload()
    tags = accumulator.Tags()["scalars"]
    if not tags:
        raise ValueError(f"{path} holds no TensorBoard scalars")
    return {
        tag: np.array([(event.step, event.value) for event in accumulator.Scalars(tag)], dtype=float).reshape(-1, 2)
        for tag in tags
    }


def read_monitor(directory: Path, window: int) -> dict[str, np.ndarray]:
    """The success rate of training episodes from every ``*monitor.csv`` of ``directory`` (one per env), averaged over
    the last ``window`` episodes (fewer at the start), against the env steps of all envs together."""
    try:
        episodes = load_results(str(directory))
    except (AssertionError, ValueError) as error:  # load_results asserts the '#{...}' header line
        raise ValueError(f"{directory} holds a *monitor.csv that is not a Monitor log: {error!r}") from error
    if episodes.empty:  # no finished episode yet (load_results then drops the info_keywords columns)
        return {"rollout/success_rate": np.empty((0, 2))}
    if "is_success" not in episodes.columns:
        raise ValueError(
            f"{directory}: the monitor logs have no is_success column: Monitor(info_keywords=('is_success',))"
        )
    steps, _ = ts2xy(episodes, X_TIMESTEPS)
    # SB3's rollout/success_rate averages a deque of up to stats_window_size episodes, so the first points average
    # fewer (results_plotter.window_func would drop the first window - 1 episodes instead)
    success = episodes["is_success"].astype(float).rolling(window, min_periods=1).mean()
    return {"rollout/success_rate": np.stack([steps, success.to_numpy()], axis=1).reshape(-1, 2)}


def select_criteria(
    series: dict[str, np.ndarray], metrics: Sequence[str], source: str, path: Path
) -> dict[str, np.ndarray]:
    """``metric -> (K, 2)`` curves of one source: ``eval/`` keys when any criterion was logged there (``"auto"``),
    else ``rollout/``; criteria the source did not log are empty."""
    sources = ("eval", "rollout") if source == "auto" else (source,)
    prefix = next((p for p in sources if any(f"{p}/{m}" in series for m in metrics)), None)
    if prefix is None:
        raise ValueError(f"{path} has none of the keys {[f'{s}/{m}' for s in sources for m in metrics]}")
    return {metric: series.get(f"{prefix}/{metric}", np.empty((0, 2))) for metric in metrics}


def _read_log(path: Path, window: int) -> dict[str, np.ndarray]:
    if path.is_dir():
        if (path / "progress.csv").is_file():
            return read_progress(path / "progress.csv")
        if any(path.glob(f"{EVENTS_PREFIX}*")):
            return read_tensorboard(path)
        if get_monitor_files(str(path)):
            return read_monitor(path, window)
        runs = sorted({events.parent.name for events in path.glob(f"*/{EVENTS_PREFIX}*")})
        hint = f"; its subfolders {runs} are TensorBoard runs: give each (one seed each)" if runs else ""
        raise FileNotFoundError(
            f"{path} holds neither a progress.csv, TensorBoard event files ({EVENTS_PREFIX}*) nor a *monitor.csv{hint}"
        )
    if not path.is_file():
        raise FileNotFoundError(f"run log not found: {path}")
    if path.name.startswith(EVENTS_PREFIX):
        return read_tensorboard(path)
    if path.name.endswith(Monitor.EXT):
        # load_results reads a folder: every env's monitor file of the run, so the folder must hold only this run's
        others = sorted(set(get_monitor_files(str(path.parent))) - {str(path)})
        if others:
            raise ValueError(f"{path}: give its folder, whose monitor logs ({len(others) + 1}) are read together")
        return read_monitor(path.parent, window)
    return read_progress(path)


def load_run(
    path: str | os.PathLike, metrics: Sequence[str] = CRITERIA, source: str = "auto", window: int = 100
) -> dict[str, np.ndarray]:
    """One run's curves: ``metric -> (K, 2)`` array of ``(env steps, value)`` points (empty where not logged).

    :param path: a ``progress.csv``, a TensorBoard event file, a monitor CSV, or a run directory holding one of them
        (``progress.csv`` first, then event files, then all its ``*monitor.csv``)
    :param metrics: the criteria (see :data:`bimanual_gym.metrics.CRITERIA`)
    :param source: ``"eval"``, ``"rollout"`` or ``"auto"`` (``eval/`` keys when logged, else ``rollout/``); Monitor
        logs are training episodes (``rollout``) with the success rate only
    :param window: episodes averaged into the success rate of Monitor logs (SB3's ``stats_window_size``)
    """
    if source not in SOURCES:
        raise ValueError(f"source must be one of {SOURCES}, got {source!r}")
    if window < 1:
        raise ValueError(f"window must be at least 1, got {window}")
    path = Path(path)
    return select_criteria(_read_log(path, window), metrics, source, path)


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
            line = ax.plot(steps, mean, color=f"C{color}", label=f"{method} ({_count(len(seeds), 'seed')})")[0]
            ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.25, linewidth=0)
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # "150k": full step counts run into each other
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


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"
