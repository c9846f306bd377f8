"""The committed study results agree with themselves: the tables are what the report makes of the per-run files, every
finished run ships its model, which loads without reading any pickle, and the run counts quoted in the docs are the
committed ones."""

from __future__ import annotations

import json
import re
import subprocess
import warnings
from pathlib import Path

import pytest

from sb3_dair.study.report import collect, markdown_tables, summary_csv
from sb3_dair.study.validation import load_study

ROOT = Path(__file__).resolve().parents[1]
#: what the tracked files under ``results/`` may add up to (the front-door issue: a clone a newcomer can afford)
RESULTS_LIMIT_BYTES = 60_000_000
STUDIES = [
    "confirm_dair_coef",
    "cpu_repro",
    "cpu_repro_extra_seeds",
    "fetch_stretch",
    "long_door",
    "long_pilot",
    "long_rearrange",
    "long_rearrange_collision",
    "search_door_budget",
    "search_door_demonstrations",
    "search_door_sparse",
    "search_rearrange",
    "search_rearrange_informative",
    "search_rearrange_demonstrations",
    "search_rearrange_lr",
    "search_rearrange_split",
    "search_rearrange_utd",
    "sweep_dair_coef",
]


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
def test_every_method_s_models_load_without_trusting_the_file(name):
    """What the issue promises: anyone can re-evaluate a committed model with ``python -m sb3_dair evaluate``, which
    reads no pickle unless told to (``--trust-model``)."""
    import gymnasium as gym

    from sb3_dair.evaluation import load_model

    study = load_study(ROOT / "studies" / f"{name}.yaml")
    finished = set(finished_runs(name))
    trained = {
        (run.task.name, run.method.name) for run in study.runs() if run.directory(ROOT / "results" / name) in finished
    }
    checked = set()
    for run in study.runs():  # one model per (task, method): the file format is the method's, not the seed's
        folder = run.directory(ROOT / "results" / name)
        if (run.task.name, run.method.name) in checked or not (folder / "model.zip").is_file():
            continue
        env_id, env_kwargs = run.task.env()
        env = gym.make(env_id, **env_kwargs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # models trained before stock SAC recorded its task
            model, _, _ = load_model(folder / "model.zip", env)
        action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
        assert env.action_space.contains(action), run.key
        env.close()
        checked.add((run.task.name, run.method.name))
    # a study still running has no model yet for a method none of whose runs has finished
    assert checked == trained and checked, (checked, trained)


@pytest.mark.parametrize("name", STUDIES)
def test_every_finished_run_ships_its_model(name):
    runs = finished_runs(name)
    assert runs
    for run in runs:
        assert (run / "model.zip").stat().st_size > 0, run
    # a running study keeps its full checkpoints in the run folders on local disk; what must never land is in git
    folder = ROOT / "results" / name
    committed = [path.relative_to(folder) for path in tracked_results() if path.is_relative_to(folder)]
    checkpoints = [path for path in committed if "checkpoint" in path.parts]
    assert not checkpoints, f"replay-buffer checkpoints are not committed: {checkpoints[:3]}"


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


#: the committed models saved before every study model recorded its task (docs/results.md, "Files")
MODELS_WITHOUT_TASK = {
    *(
        f"cpu_repro/runs/{task}/sac_mlp/seed{seed}/model.zip"
        for task in ("push_door", "rearrange_2disc")
        for seed in range(3)
    ),
    *(f"search_rearrange/runs/rearrange_2disc/{method}/seed0/model.zip" for method in ("attention", "dair")),
}


def test_only_the_documented_models_lack_their_task_record():
    from sb3_dair.tools.model_zip import ModelFile
    from sb3_dair.tools.task_record import TASK_KEY

    models = sorted((ROOT / "results").glob("**/model.zip"))
    without = {str(path.relative_to(ROOT / "results")) for path in models if TASK_KEY not in ModelFile.open(path).raw}
    assert without == MODELS_WITHOUT_TASK
    assert "Eight committed models were saved before" in (ROOT / "docs" / "results.md").read_text()


def tracked_results() -> list[Path]:
    """The files under ``results/`` that git tracks: what a clone gets (local checkpoints and temp files are not)."""
    try:
        listing = subprocess.run(
            ["git", "ls-files", "-z", "results"], cwd=ROOT, capture_output=True, check=True, text=True
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: which result files are committed is unknown")
    return [ROOT / name for name in listing.split("\0") if name]


def test_every_committed_model_is_a_slim_policy_only_file():
    from sb3_dair.tools.model_zip import ModelFile

    files = tracked_results()
    models = [path for path in files if path.name == "model.zip"]
    assert models
    full = [str(path.relative_to(ROOT)) for path in models if not ModelFile.open(path).slim]
    assert not full, f"convert with python -m sb3_dair slim: {full}"
    assert not [path for path in files if path.name.startswith("stage")], "stage models are local only"


def test_the_committed_results_stay_within_their_size_limit():
    files = tracked_results()
    total = sum(path.stat().st_size for path in files if path.is_file())
    assert 0 < total <= RESULTS_LIMIT_BYTES, f"tracked results/ is {total / 1e6:.1f} MB"
