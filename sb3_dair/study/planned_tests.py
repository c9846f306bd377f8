"""The study's planned tests: comparisons fixed in the study file before its runs, tested on the runs' final results.

Each test asks whether one criterion of one method lies above that of another on one task (or, after transfer, on
another object count), with the run as the unit: the exact one-sided Mann-Whitney U test. Its p-value counts, over
every way of splitting the pooled runs into two groups of the planned sizes, how often U reaches the observed value
(from the runs' midranks, so it stays exact when runs tie). A test is decided only on all of its planned runs: while
some are still running it waits, and a failed run, or one where the criterion is undefined, leaves it undecided
instead of being dropped from it. A waiting test also says the smallest p-value its unfinished runs could still give,
over every way their results could fall among the finished ones (ties included), so that a test that can no longer
be shown is seen to be so before its last runs finish; it is still decided only on all of them.
"""

from __future__ import annotations

import dataclasses
import itertools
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
    #: waiting tests: the smallest p-value any results of the unfinished runs could give (``None``: too many to try)
    best_reachable_p: float | None = None
    reason: str = ""

    @property
    def shown(self) -> bool:
        """Whether the test is decided in favour of ``greater`` at its level."""
        return self.status == "decided" and self.p_value is not None and self.p_value <= self.test.level

    @property
    def can_still_be_shown(self) -> bool | None:
        """For a waiting test: whether some results of its unfinished runs would show it (``None``: not known)."""
        if self.status != "waiting" or self.best_reachable_p is None:
            return None
        return self.best_reachable_p <= self.test.level


#: most (completions x splits) rank sums :func:`best_reachable_p` enumerates before it gives up
MAX_ENUMERATED = 20_000_000
#: rank sums :func:`best_reachable_p` holds in memory at once
CHUNK_RANK_SUMS = 200_000


def mann_whitney_greater(greater: list[float], than: list[float]) -> tuple[float, float, float]:
    """U of ``greater`` against ``than`` (ties count one half), its exact one-sided p-value and the smallest p-value
    the group sizes allow (one over the number of splits)."""
    values = np.asarray([*greater, *than], dtype=float)[None]
    u_statistic, p_value = _exact_u_tests(values, len(greater))
    return float(u_statistic[0]), float(p_value[0]), 1.0 / math.comb(len(greater) + len(than), len(greater))


def best_reachable_p(greater: list[float], than: list[float], missing_greater: int, missing_than: int) -> float | None:
    """The smallest exact p-value of :func:`mann_whitney_greater` once ``missing_greater`` more values join
    ``greater`` and ``missing_than`` more join ``than``, over every place they could take among the known values
    (equal to one, or between two, in any order among themselves). Only the order of the pooled values matters to the
    test, so trying one value per place covers every outcome. ``None`` when that takes more than
    :data:`MAX_ENUMERATED` rank sums."""
    m, n = len(greater) + missing_greater, len(than) + missing_than
    if not greater and not than:  # every new value of ``greater`` above every one of ``than``: the observed split only
        return 1.0 / math.comb(m + n, m)
    known = sorted(set(greater) | set(than))
    n_missing = missing_greater + missing_than
    # Integer stand-ins with the same order: known value j at (j + 1) * (n_missing + 1), n_missing distinct slots in
    # each gap, below the first and above the last.
    stride = n_missing + 1
    position = {value: (j + 1) * stride for j, value in enumerate(known)}
    places = sorted({*position.values(), *(gap * stride + slot for gap in range(len(known) + 1)
                                           for slot in range(1, stride))})  # fmt: skip
    completions = math.comb(len(places) + missing_greater - 1, missing_greater) * math.comb(
        len(places) + missing_than - 1, missing_than
    )
    if completions * math.comb(m + n, m) > MAX_ENUMERATED:
        return None
    fixed_greater = [position[value] for value in greater]
    fixed_than = [position[value] for value in than]
    rows = (
        [*fixed_greater, *added_greater, *fixed_than, *added_than]
        for added_greater in itertools.combinations_with_replacement(places, missing_greater)
        for added_than in itertools.combinations_with_replacement(places, missing_than)
    )
    chunk = max(1, CHUNK_RANK_SUMS // math.comb(m + n, m))  # bounds the memory of one batch of rank sums
    best = 1.0
    while batch := list(itertools.islice(rows, chunk)):
        best = min(best, float(_exact_u_tests(np.asarray(batch, dtype=float), m)[1].min()))
    return best


def _exact_u_tests(values: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """U and exact one-sided p-value of each row of ``values`` (its first ``m`` entries one group, the rest the other):
    U is the group's midrank sum less ``m (m + 1) / 2``, and p the share of all ``m``-subsets of the row whose rank
    sum reaches the group's."""
    from scipy import stats

    ranks = stats.rankdata(values, axis=1)  # midranks: a tie counts one half in U
    observed = ranks[:, :m].sum(axis=1)
    all_splits = itertools.combinations(range(values.shape[1]), m)
    chunk = max(1, CHUNK_RANK_SUMS // len(values))  # large groups have too many splits to hold at once
    reached = np.zeros(len(values))
    while splits := list(itertools.islice(all_splits, chunk)):
        # Midranks are multiples of one half, so these sums are exact in floating point.
        reached += (ranks[:, np.asarray(splits, dtype=np.intp)].sum(axis=2) >= observed[:, None]).sum(axis=1)
    return observed - m * (m + 1) / 2, reached / math.comb(values.shape[1], m)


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
    known = {
        method: [float(_criterion(test, by_run[(method, seed)])) for seed in test.seeds
                 if by_run[(method, seed)]["status"] == "finished"]
        for method in (test.greater, test.than)
    }  # fmt: skip
    greater, than = known[test.greater], known[test.than]
    if finished < len(planned):
        best = best_reachable_p(greater, than, len(test.seeds) - len(greater), len(test.seeds) - len(than))
        return PlannedTestResult(**base, status="waiting", best_reachable_p=best)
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
