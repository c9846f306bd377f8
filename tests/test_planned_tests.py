"""Planned tests: exact one-sided Mann-Whitney p-values, and no decision before every planned run has finished."""

import csv
from pathlib import Path

import pytest

from sb3_dair.study.planned_tests import mann_whitney_greater, run_planned_test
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
