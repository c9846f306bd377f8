"""The committed study results agree with themselves: the tables are what the report makes of the per-run files, every
finished run ships its model, and the run counts quoted in the docs are the committed ones."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from sb3_dair.study.report import collect, markdown_tables, summary_csv
from sb3_dair.study.schema import load_study

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ["cpu_repro", "search_rearrange", "search_rearrange_utd", "sweep_dair_coef"]


def finished_runs(name: str) -> list[Path]:
    results = sorted((ROOT / "results" / name / "runs").glob("*/*/seed*/result.json"))
    return [path.parent for path in results if json.loads(path.read_text())["status"] == "finished"]


@pytest.mark.parametrize("name", STUDIES)
def test_tables_are_regenerated_from_the_per_run_files(name):
    study = load_study(ROOT / "studies" / f"{name}.yaml")
    output = ROOT / "results" / name
    rows = collect(study, output)
    assert markdown_tables(study, rows) == (output / "tables.md").read_text()
    assert summary_csv(rows) == (output / "summary.csv").read_text()


@pytest.mark.parametrize("name", STUDIES)
def test_every_finished_run_ships_its_model(name):
    runs = finished_runs(name)
    assert runs
    for run in runs:
        assert (run / "model.zip").stat().st_size > 0, run
        assert not (run / "checkpoint").exists(), f"{run}: replay-buffer checkpoints are not committed"


def test_quoted_run_counts_are_the_committed_ones():
    study = load_study(ROOT / "studies" / "cpu_repro.yaml")
    total = len(study.tasks) * len(study.methods) * len(study.seeds)
    quoted = {
        doc: re.findall(r"(\d+) of (?:its )?(\d+) runs", (ROOT / doc).read_text())
        for doc in ("README.md", "docs/results.md")
    }
    assert all(quoted.values()), quoted
    expected = (str(len(finished_runs("cpu_repro"))), str(total))
    for doc, counts in quoted.items():
        assert set(counts) == {expected}, f"{doc} quotes {counts}, the committed runs are {expected}"
