"""Attention heatmaps as in the paper's Figure 6: rows = robots, columns = entities (the robots, then each region)."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.figure import Figure


def entity_labels(n_robots: int, n_regions: int) -> list[str]:
    """Column labels of an attention vector: ``robot 0 .. robot N-1``, then ``region 0 .. region M-1``."""
    return [f"robot {i}" for i in range(n_robots)] + [f"region {m}" for m in range(n_regions)]


def _check_attention(attention: np.ndarray, ndim: int, shape_name: str) -> np.ndarray:
    attention = np.asarray(attention, dtype=float)
    if attention.ndim != ndim or attention.shape[-1] <= attention.shape[-2]:
        raise ValueError(f"attention must have shape {shape_name} with E = N + M > N, got {attention.shape}")
    return attention


def _save(figure: Figure, path: str | os.PathLike | None) -> Figure:
    if path is not None:
        figure.savefig(path, dpi=100, bbox_inches="tight")
    return figure


def plot_attention_step(
    attention: np.ndarray, path: str | os.PathLike | None = None, title: str | None = None
) -> Figure:
    """Heatmap of one step's attention ``alpha`` of shape ``(N, N + M)``, each cell annotated with its probability.

    :param attention: ``alpha[i, j]``: robot ``i``'s attention to entity ``j``
    :param path: PNG file to write (``None``: only return the figure)
    :param title: figure title
    """
    attention = _check_attention(attention, 2, "(N, N + M)")
    n_robots, n_entities = attention.shape
    figure = Figure(figsize=(1.0 + 0.9 * n_entities, 0.9 + 0.7 * n_robots))
    ax = figure.subplots()
    image = ax.imshow(attention, cmap="viridis", vmin=0.0, vmax=1.0)
    for (i, j), value in np.ndenumerate(attention):
        ax.text(j, i, f"{value:.2f}", ha="center", va="center", color="white" if value < 0.6 else "black", fontsize=8)
    ax.set_xticks(range(n_entities), entity_labels(n_robots, n_entities - n_robots), rotation=30, ha="right")
    ax.set_yticks(range(n_robots), [f"robot {i}" for i in range(n_robots)])
    ax.set_xlabel("attended entity")
    if title:
        ax.set_title(title)
    figure.colorbar(image, ax=ax, fraction=0.05, label=r"$\alpha$")
    return _save(figure, path)


def plot_attention_episode(
    attention: np.ndarray, path: str | os.PathLike | None = None, title: str | None = None
) -> Figure:
    """Attention over a whole episode, ``(T, N, N + M)``: one panel per robot, time (rows) x entity (columns).

    :param attention: the stacked per-step attention (e.g. :attr:`sb3_dair.evaluation.Episode.attention`)
    :param path: PNG file to write (``None``: only return the figure)
    :param title: figure title
    """
    attention = _check_attention(attention, 3, "(T, N, N + M)")
    _, n_robots, n_entities = attention.shape
    labels = entity_labels(n_robots, n_entities - n_robots)
    figure = Figure(figsize=(1.5 + 1.6 * n_robots + 0.3 * n_entities * n_robots, 4.0), layout="constrained")
    axes = figure.subplots(1, n_robots, sharey=True, squeeze=False)[0]
    for i, ax in enumerate(axes):
        image = ax.imshow(attention[:, i], cmap="viridis", vmin=0.0, vmax=1.0, aspect="auto", interpolation="nearest")
        ax.set_xticks(range(n_entities), labels, rotation=45, ha="right")
        ax.set_title(f"robot {i}")
    axes[0].set_ylabel("step")
    figure.colorbar(image, ax=list(axes), fraction=0.05, label=r"$\alpha$")
    if title:
        figure.suptitle(title)
    return _save(figure, path)
