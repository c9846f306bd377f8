"""The paper's efficiency and safety criteria (section 3.2), computed from the per-step ``info`` of an episode.

- Domination rate: each robot's manipulating steps (steps with ``info["interacting"][i]``) over all robots' manipulating
  steps; the maximum over robots. An episode in which no robot touched anything has no domination rate: it is counted
  in ``untouched_episodes`` and left out of the mean, never reported as 0 or 50 %.
- Conflict rate: the share of steps whose ``gripper_distance`` is below ``conflict_distance``. Beyond the paper, the
  share of steps with real robot-robot contact (``robots_in_contact``) is reported as ``contact_rate``.
- N robots (the mass-point scene takes 2 to 4): domination is the most active robot's share (``1/N`` is evenly
  shared); a conflict step has *some pair* of end effectors closer than ``conflict_distance`` (``gripper_distance``
  is the smallest pairwise distance); a contact step has any two robots touching. With two robots these are the
  paper's definitions.
- Finish steps: the first step (1-based) at which ``is_success`` holds, over successful episodes only (an episode is
  successful when ``is_success`` holds at its last step). The success rate is reported beside them.
- Beyond the paper, ``goals_reached``: the share of the task's goal regions at their goals at the episode's last step
  (``info["goal_reached"]``, helper regions such as a door included), which tells a failed episode that placed one
  object of two from one that placed none. It is reported beside the criteria, not among them, and is ``None`` for
  step infos without ``goal_reached`` (the criteria need only the keys above). ``goals_reached_by_region`` splits it
  into each region's share of episodes (in region order), so a door held open is told from an object placed.

:func:`summarize` averages episodes of one model; :func:`aggregate` averages several models' (seeds') summaries, as the
paper's tables report mean +- std over seeds.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: gripper-centre distance below which a step is a conflict step. The paper leaves the threshold open; 10 cm is
#: about one Fetch gripper width, so the grippers are about to touch.
DEFAULT_CONFLICT_DISTANCE = 0.1

#: the criteria of a summary, in the order tables and plots show them (each has a ``<name>_std`` beside it)
CRITERIA = ("success_rate", "domination_rate", "conflict_rate", "contact_rate", "finish_steps")


@dataclass(frozen=True)
class EpisodeMetrics:
    """The criteria of one episode (``domination`` and ``finish_step`` are ``None`` when undefined)."""

    success: bool
    domination: float | None
    conflict_rate: float
    contact_rate: float
    finish_step: int | None
    length: int
    goals_reached: float | None
    regions_reached: tuple[bool, ...] | None = None


def episode_metrics(infos: Sequence[dict], conflict_distance: float = DEFAULT_CONFLICT_DISTANCE) -> EpisodeMetrics:
    """Metrics of one episode from its step infos, in order (reset info excluded)."""
    if len(infos) == 0:
        raise ValueError("infos must hold at least one step")
    if not np.isfinite(conflict_distance) or conflict_distance <= 0:
        raise ValueError(f"conflict_distance must be a finite number > 0, got {conflict_distance!r}")
    manipulating = np.sum([np.asarray(info["interacting"], dtype=bool) for info in infos], axis=0)
    total = manipulating.sum()
    successes = np.flatnonzero([bool(info["is_success"]) for info in infos])
    reached = np.asarray(infos[-1]["goal_reached"], dtype=bool).ravel() if "goal_reached" in infos[-1] else None
    return EpisodeMetrics(
        success=bool(infos[-1]["is_success"]),
        domination=float(manipulating.max() / total) if total > 0 else None,
        conflict_rate=float(np.mean([info["gripper_distance"] < conflict_distance for info in infos])),
        contact_rate=float(np.mean([bool(info["robots_in_contact"]) for info in infos])),
        finish_step=int(successes[0]) + 1 if len(successes) else None,
        length=len(infos),
        goals_reached=None if reached is None else float(np.mean(reached)),
        regions_reached=None if reached is None else tuple(bool(r) for r in reached),
    )


def _mean_std(values: list[float]) -> tuple[float, float]:
    return (float(np.mean(values)), float(np.std(values))) if values else (float("nan"), float("nan"))


def _per_region(rows: list[Sequence[float]]) -> tuple[list[float], list[float]] | tuple[None, None]:
    """Per-region mean and standard deviation of equally long rows; ``None`` when there are none or their lengths
    differ (rows from tasks with different region counts, e.g. a training window across curriculum stages)."""
    if not rows or len({len(row) for row in rows}) != 1:
        return None, None
    values = np.asarray(rows, dtype=float)
    return values.mean(axis=0).tolist(), values.std(axis=0).tolist()


def summarize(episodes: Iterable[EpisodeMetrics]) -> dict[str, Any]:
    """Mean and standard deviation of every criterion over episodes (NaN where no episode defines it), and
    ``goals_reached_by_region`` (with its ``_std``): each region's share of episodes that end with it at its goal, a
    list in region order (``None`` where it is undefined, see :func:`_per_region`)."""
    episodes = list(episodes)
    summary: dict[str, Any] = {"episodes": len(episodes)}
    dominations = [e.domination for e in episodes if e.domination is not None]
    finishes = [float(e.finish_step) for e in episodes if e.success and e.finish_step is not None]
    values = {
        "success_rate": [float(e.success) for e in episodes],
        "domination_rate": dominations,
        "conflict_rate": [e.conflict_rate for e in episodes],
        "contact_rate": [e.contact_rate for e in episodes],
        "finish_steps": finishes,
    }
    for name in CRITERIA:
        summary[name], summary[f"{name}_std"] = _mean_std(values[name])
    summary["untouched_episodes"] = len(episodes) - len(dominations)
    reached = [e.goals_reached for e in episodes if e.goals_reached is not None]
    summary["goals_reached"], summary["goals_reached_std"] = _mean_std(reached)
    by_region = [e.regions_reached for e in episodes if e.regions_reached is not None]
    summary["goals_reached_by_region"], summary["goals_reached_by_region_std"] = _per_region(by_region)
    return summary


def aggregate(summaries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean and standard deviation *across runs* (models, seeds) of the per-run means of :func:`summarize`.

    A run whose criterion is NaN (e.g. no successful episode, so no finish steps) is left out of that criterion;
    ``<name>_runs`` counts the runs that define it. ``episodes`` and ``untouched_episodes`` are totals.
    ``goals_reached_by_region`` is averaged region by region over the runs that define it (summaries written before
    it existed lack the key), ``None`` when their region counts differ.
    """
    if len(summaries) == 0:
        raise ValueError("summaries must hold at least one run")
    result: dict[str, Any] = {
        "runs": len(summaries),
        "episodes": int(sum(s["episodes"] for s in summaries)),
        "untouched_episodes": int(sum(s["untouched_episodes"] for s in summaries)),
    }
    for name in (*CRITERIA, "goals_reached"):
        defined = [float(s[name]) for s in summaries if np.isfinite(s[name])]
        result[name], result[f"{name}_std"] = _mean_std(defined)
        result[f"{name}_runs"] = len(defined)
    by_region = [s["goals_reached_by_region"] for s in summaries if s.get("goals_reached_by_region") is not None]
    result["goals_reached_by_region"], result["goals_reached_by_region_std"] = _per_region(by_region)
    result["goals_reached_by_region_runs"] = len(by_region)
    return result
