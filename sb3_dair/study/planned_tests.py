"""The study's planned tests: comparisons fixed in the study file before its runs, tested on the runs' final results.

Each test asks whether one criterion of one method lies above that of another on one task (or, after transfer, on
another object count), with the run as the unit: the exact one-sided Mann-Whitney U test. Its p-value counts, over
every way of splitting the pooled runs into two groups of the planned sizes, how often U reaches the observed value
(``scipy.stats.permutation_test``, which stays exact when runs tie). A test is decided only on all of its planned
runs: while some are still running it waits, and a failed run, or one where the criterion is undefined, leaves it
undecided instead of being dropped from it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from sb3_dair.study.schema import PlannedTest, Study


@dataclasses.dataclass(frozen=True)
class PlannedTestResult:
    """The outcome of a :class:`~sb3_dair.study.schema.PlannedTest`: ``status`` is ``"decided"``, ``"waiting"`` (some
    planned runs have not finished yet) or ``"undecided"`` (``reason`` says which run keeps it from being tested)."""

    test: PlannedTest
    status: str
    finished: int
    planned: int
    greater_values: tuple[float, ...] = ()
    than_values: tuple[float, ...] = ()
    u_statistic: float | None = None
    p_value: float | None = None
    smallest_p: float | None = None
    reason: str = ""

    @property
    def shown(self) -> bool:
        """Whether the test is decided in favour of ``greater`` at its level."""
        return self.status == "decided" and self.p_value is not None and self.p_value <= self.test.level


def mann_whitney_greater(greater: list[float], than: list[float]) -> tuple[float, float, float]:
    """U of ``greater`` against ``than`` (ties count one half), its exact one-sided p-value and the smallest p-value
    the group sizes allow (one over the number of splits)."""
    from scipy import stats

    def u_statistic(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        difference = x[..., :, None] - y[..., None, :]
        return (difference > 0).sum(axis=(-2, -1)) + 0.5 * (difference == 0).sum(axis=(-2, -1))

    result = stats.permutation_test(
        (np.asarray(greater, dtype=float), np.asarray(than, dtype=float)), u_statistic, vectorized=True,
        permutation_type="independent", alternative="greater", n_resamples=np.inf,
    )  # fmt: skip
    return float(result.statistic), float(result.pvalue), 1.0 / math.comb(len(greater) + len(than), len(greater))


def run_planned_test(test: PlannedTest, rows: list[dict[str, Any]]) -> PlannedTestResult:
    """Test ``test`` on the study's collected ``rows`` (:func:`sb3_dair.study.report.collect`)."""
    by_run = {(row["method"], row["seed"]): row for row in rows if row["task"] == test.task}
    planned = [(method, seed) for method in (test.greater, test.than) for seed in test.seeds]
    finished = sum(by_run[run]["status"] == "finished" for run in planned)
    base = {"test": test, "finished": finished, "planned": len(planned)}
    for method, seed in planned:
        row = by_run[(method, seed)]
        if row["status"] in ("failed", "stale"):
            return PlannedTestResult(**base, status="undecided", reason=f"{method} seed {seed} is {row['status']}")
        if row["status"] == "finished" and not _defined(_criterion(test, row)):
            where = "" if test.evaluated_on is None else f" evaluated on {test.evaluated_on} object(s)"
            reason = f"{method} seed {seed} has no {test.metric}{where}"
            return PlannedTestResult(**base, status="undecided", reason=reason)
    if finished < len(planned):
        return PlannedTestResult(**base, status="waiting")
    greater, than = ([float(_criterion(test, by_run[(method, seed)])) for seed in test.seeds]
                     for method in (test.greater, test.than))  # fmt: skip
    u_statistic, p_value, smallest_p = mann_whitney_greater(greater, than)
    return PlannedTestResult(**base, status="decided", greater_values=tuple(greater), than_values=tuple(than),
                             u_statistic=u_statistic, p_value=p_value, smallest_p=smallest_p)  # fmt: skip


def run_planned_tests(study: Study, rows: list[dict[str, Any]]) -> list[PlannedTestResult]:
    return [run_planned_test(test, rows) for test in study.planned_tests]


def _criterion(test: PlannedTest, row: dict[str, Any]) -> Any:
    """The run's value of the test's criterion: on the task it trained for, or after transfer to ``evaluated_on``."""
    if test.evaluated_on is None:
        return row["final"][test.metric]
    return row.get("transfer", {}).get(str(test.evaluated_on), {}).get(test.metric)


def _defined(value: Any) -> bool:
    return value is not None and math.isfinite(value)
