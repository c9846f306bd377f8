"""Planned tests: exact one-sided Mann-Whitney p-values, and no decision before every planned run has finished."""

import csv
import itertools
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from sb3_dair.study.planned_tests import best_reachable_p, mann_whitney_greater, run_planned_test
from sb3_dair.study.report import planned_tests_markdown
from sb3_dair.study.schema import PlannedTest

ROOT = Path(__file__).resolve().parents[1]
TEST = PlannedTest("t", "task", "success_rate", "dair", "attention", (0, 1, 2, 3), 0.05)


def rows(dair, attention, statuses=None):
    statuses = statuses or {}
    out = []
    for method, values in (("dair", dair), ("attention", attention)):
        for seed, value in enumerate(values):
            status = statuses.get((method, seed), "finished")
            row = {"task": "task", "method": method, "seed": seed, "status": status}
            if status == "finished":
                row["final"] = {"success_rate": value}
            out.append(row)
    return out


def test_exact_p_values():
    # complete separation of four runs against four: one split in the 70
    assert mann_whitney_greater([0.9, 0.92, 0.94, 0.96], [0.5, 0.6, 0.7, 0.8]) == (16.0, 1 / 70, 1 / 70)
    assert mann_whitney_greater([0.5, 0.6, 0.7, 0.8], [0.9, 0.92, 0.94, 0.96])[1] == 1.0
    # ties count one half and the p-value stays exact: U = 2.5 + 2.5 + 2, reached or passed by 4 of the 20 splits
    assert mann_whitney_greater([0.9, 0.9, 0.8], [0.9, 0.7, 0.6]) == (7.0, 4 / 20, 1 / 20)


def u_by_pairs(x, y, axis=-1):
    """U counted pair by pair, the reference for the rank-sum computation."""
    difference = x[..., :, None] - y[..., None, :]
    return (difference > 0).sum(axis=(-2, -1)) + 0.5 * (difference == 0).sum(axis=(-2, -1))


def test_exact_p_values_agree_with_scipys_permutation_test_on_tied_runs():
    rng = np.random.default_rng(0)
    for _ in range(20):
        greater, than = rng.choice([0.0, 0.1, 0.2], size=int(rng.integers(2, 5))), rng.choice([0.0, 0.1, 0.2], size=3)
        reference = stats.permutation_test(
            (greater, than), u_by_pairs, vectorized=True, permutation_type="independent", alternative="greater",
            n_resamples=np.inf,
        )  # fmt: skip
        u_statistic, p_value, _ = mann_whitney_greater(list(greater), list(than))
        assert u_statistic == reference.statistic and p_value == pytest.approx(reference.pvalue)


@pytest.mark.parametrize(
    ("greater", "than", "missing"),
    [([0.26, 0.4, 0.2], [0.32, 0.36, 0.16], (1, 1)), ([1.0, 1.0], [2.0], (0, 2)), ([0.2, 0.0], [0.1, 0.2, 0.1], (2, 1)),
     ([0.5], [0.5, 0.1], (2, 1))],
)  # fmt: skip
def test_the_best_reachable_p_is_the_smallest_over_every_outcome_of_the_missing_runs(greater, than, missing):
    """Brute force over outcomes on a grid finer than the known values (so ties with them and between the new runs are
    tried), against the enumeration by place. Ties can give a smaller p than placing the new runs beyond every other."""
    grid = sorted(
        {*greater, *than, -1.0, 9.0, *(v + d for v in {*greater, *than} for d in (-0.01, -0.005, 0.005, 0.01))}
    )
    outcomes = itertools.product(
        itertools.combinations_with_replacement(grid, missing[0]),
        itertools.combinations_with_replacement(grid, missing[1]),
    )
    brute = min(mann_whitney_greater([*greater, *new_g], [*than, *new_t])[1] for new_g, new_t in outcomes)
    assert best_reachable_p(greater, than, *missing) == pytest.approx(brute)


def test_the_best_reachable_p_of_the_extra_seed_study_after_seed_6():
    """docs/results.md: after seeds 4-6 the one-disc test could no longer be shown; its seed 7 could at best give
    p = 10/70 = 0.14 (ties with the best DAIR and worst Attention run), not the 12/70 of beating every run outright."""
    best = best_reachable_p([0.26, 0.40, 0.20], [0.32, 0.36, 0.16], 1, 1)
    assert best == pytest.approx(10 / 70) and best > 0.05
    far_apart = mann_whitney_greater([0.26, 0.40, 0.20, 1.0], [0.32, 0.36, 0.16, 0.0])[1]
    assert far_apart == pytest.approx(12 / 70)


def test_the_best_reachable_p_without_finished_runs_is_the_smallest_possible():
    assert best_reachable_p([], [], 4, 4) == pytest.approx(1 / 70)
    assert best_reachable_p([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.1] * 6, 2, 2) is None  # too many outcomes to enumerate


def test_the_sweep_lead_quoted_in_the_docs():
    """docs/results.md: the eight sweep runs with the term against the two without it, p = 0.044 (2 of 45)."""
    summary = list(csv.DictReader((ROOT / "results" / "sweep_dair_coef" / "summary.csv").open()))
    with_term = [float(row["success_rate"]) for row in summary if row["method"] != "coef_0"]
    without = [float(row["success_rate"]) for row in summary if row["method"] == "coef_0"]
    _, p_value, smallest = mann_whitney_greater(with_term, without)
    assert p_value == pytest.approx(2 / 45) and smallest == pytest.approx(1 / 45)
    assert "p = 0.044" in (ROOT / "docs" / "results.md").read_text()


def test_a_test_is_decided_only_on_all_its_runs():
    decided = run_planned_test(TEST, rows([0.9, 0.92, 0.94, 0.96], [0.5, 0.6, 0.7, 0.8]))
    assert decided.status == "decided" and decided.shown and decided.p_value == pytest.approx(1 / 70)
    assert decided.greater_values == (0.9, 0.92, 0.94, 0.96) and decided.finished == decided.planned == 8

    not_shown = run_planned_test(TEST, rows([0.9, 0.92, 0.94, 0.6], [0.5, 0.95, 0.7, 0.8]))
    assert not_shown.status == "decided" and not not_shown.shown

    waiting = run_planned_test(TEST, rows([0.9] * 4, [0.5] * 4, {("attention", 3): "missing"}))
    assert waiting.status == "waiting" and waiting.p_value is None and waiting.finished == 7
    assert waiting.best_reachable_p == pytest.approx(1 / 70) and waiting.can_still_be_shown and not waiting.shown
    lost = run_planned_test(TEST, rows([0.1, 0.2, 0.9, 0.9], [0.5, 0.6, 0.7, 0.5], {("dair", 3): "running"}))
    assert lost.status == "waiting" and lost.best_reachable_p > 0.05 and lost.can_still_be_shown is False

    failed = run_planned_test(TEST, rows([0.9] * 4, [0.5] * 4, {("attention", 3): "failed"}))
    assert failed.status == "undecided" and failed.reason == "attention seed 3 is failed" and not failed.shown

    undefined = run_planned_test(TEST, rows([0.9, None, 0.9, 0.9], [0.5] * 4))
    assert undefined.status == "undecided" and undefined.reason == "dair seed 1 has no success_rate"


def test_only_the_planned_seeds_count():
    two_seeds = PlannedTest("t", "task", "success_rate", "dair", "attention", (2, 3), 0.05)
    result = run_planned_test(two_seeds, rows([0.1, 0.1, 0.9, 0.9], [0.9, 0.9, 0.5, 0.5]))
    assert result.status == "decided" and result.greater_values == (0.9, 0.9) and result.p_value == pytest.approx(1 / 6)


def test_a_test_after_transfer_reads_the_transfer_evaluation():
    one_disc = PlannedTest("t", "task", "success_rate", "dair", "attention", (0, 1, 2, 3), 0.05, evaluated_on=1)
    runs = rows([0.0] * 4, [0.5] * 4)  # on the trained task Attention is ahead ...
    for row, value in zip(runs, [0.9, 0.92, 0.94, 0.96, 0.5, 0.6, 0.7, 0.8], strict=True):
        row["transfer"] = {"1": {"success_rate": value}}  # ... on one object DAIR is
    result = run_planned_test(one_disc, runs)
    assert result.status == "decided" and result.shown and result.greater_values == (0.9, 0.92, 0.94, 0.96)

    del runs[0]["transfer"]["1"]
    undefined = run_planned_test(one_disc, runs)
    assert (
        undefined.status == "undecided"
        and undefined.reason == "dair seed 0 has no success_rate evaluated on 1 object(s)"
    )


def test_the_report_says_whether_a_waiting_test_can_still_be_shown():
    still = run_planned_test(TEST, rows([0.9] * 4, [0.5] * 4, {("attention", 3): "missing"}))
    lost = run_planned_test(TEST, rows([0.1, 0.2, 0.9, 0.9], [0.5, 0.6, 0.7, 0.5], {("dair", 3): "running"}))
    table = "\n".join(planned_tests_markdown([still, lost]))
    assert "| 7/8 | - | - | - | 0.05 | waiting for its runs; can still be shown: at best p = 0.014 |" in table
    assert f"can no longer be shown at level 0.05: at best p = {lost.best_reachable_p:.3f} |" in table
