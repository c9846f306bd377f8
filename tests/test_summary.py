"""The figures of the README and of docs/results.md and docs/preset_search.md are the committed results': the summary
table is what ``study report --summary`` makes of the per-run files, and every number of the preset search's table is
the committed runs'."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from sb3_dair.study.planned_tests import run_planned_tests
from sb3_dair.study.report import collect
from sb3_dair.study.schema import StudyError
from sb3_dair.study.summary import SUMMARY_FILE, pooled_runs, summary_markdown
from sb3_dair.study.validation import load_study

ROOT = Path(__file__).resolve().parents[1]
SUMMARY_STUDIES = ("cpu_repro", "cpu_repro_extra_seeds")  # the README's: its command names them in this order


def studies(*names: str) -> list:
    return [load_study(ROOT / "studies" / f"{name}.yaml") for name in names]


def output_dirs(loaded: list) -> list[Path]:
    return [ROOT / study.output_dir for study in loaded]


@pytest.fixture(scope="module")
def summary() -> str:
    loaded = studies(*SUMMARY_STUDIES)
    return summary_markdown(loaded, pooled_runs(loaded, output_dirs(loaded)))


def test_committed_summary_is_regenerated_from_the_per_run_files(summary):
    assert summary == (ROOT / "results" / "summary" / SUMMARY_FILE).read_text()


@pytest.mark.parametrize("doc", ["README.md", "docs/results.md"])
def test_documents_show_the_generated_summary_table(summary, doc):
    table = summary.split("\n\n")[0]
    assert table in (ROOT / doc).read_text(), f"{doc}: its summary table is not results/summary/{SUMMARY_FILE}'s"


def test_summary_pools_the_extra_seeds_as_seeds_of_the_grid(summary):
    cells = [[cell.strip() for cell in line.strip("|").split("|")] for line in summary.splitlines()[2:] if line]
    seeds = {(row[0], row[1]): row[2] for row in cells if len(row) > 2}
    assert seeds[("rearrange_2disc", "DAIR")] == seeds[("rearrange_2disc", "Attention")] == "8"  # seeds 0-2 and 3-7
    assert seeds[("rearrange_2disc", "MADDPG+MLP")] == seeds[("push_door", "DAIR")] == "3"  # the grid's alone


def test_runs_of_other_settings_are_not_pooled():
    """The preset search's step 1 runs the grid's task and methods with another budget: not more seeds of the grid."""
    loaded = studies("cpu_repro", "search_rearrange")
    with pytest.raises(StudyError, match="rearrange_2disc/dair: studies cpu_repro and search_rearrange"):
        pooled_runs(loaded, output_dirs(loaded))


# -- docs/preset_search.md -------------------------------------------------------------------------------------------

PRESET_SEARCH = ROOT / "docs" / "preset_search.md"


def preset_rows() -> list[list[str]]:
    """The cells of the preset search table's data rows."""
    lines = [line for line in PRESET_SEARCH.read_text().splitlines() if line.startswith("| ")]
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines[1:]]  # the first is the header


def test_preset_search_table_is_the_committed_runs():
    rows = preset_rows()
    assert len(rows) == 12
    for step, task, changed, budget, dair, attention, _, study_file in rows:
        study = load_study(ROOT / "studies" / study_file.strip("`"))
        task = task.strip("`")
        assert f"{study.tasks[task].budget // 1000}k" == budget, (step, budget)
        methods = re.findall(r"`(\w+[\w-]*)`", changed.partition("(methods")[2]) or ["dair", "attention"]
        success = {
            row["method"]: f"{row['final']['success_rate']:.2f}"
            for row in collect(study, ROOT / study.output_dir)
            if row["task"] == task and row["seed"] == 0 and row["status"] == "finished"
        }
        assert [success[method] for method in methods] == [dair, attention], (step, task, changed)


def test_one_disc_learning_point_quoted_in_the_preset_search():
    """'One disc alone first reaches 0.8 success on the dair_coef sweep's learning curves after 50-100k env steps'."""
    first = []
    for path in sorted((ROOT / "results" / "sweep_dair_coef" / "runs").glob("*/*/seed*/result.json")):
        curve = json.loads(path.read_text())["curve"]
        first.append(next(point["num_timesteps"] for point in curve if point["success_rate"] >= 0.8))
    assert f"after {min(first) // 1000}-{max(first) // 1000}k env steps" in " ".join(PRESET_SEARCH.read_text().split())


def test_main_job_figures_quoted_in_the_readme():
    metrics = [json.loads((ROOT / f"results/main_job/seed{k}/metrics.json").read_text()) for k in range(3)]
    readme = " ".join((ROOT / "README.md").read_text().split())
    success = [f"{m['success_rate']:.2f}" for m in metrics]
    assert f"seeds 0, 1 and 2 reached {success[0]}, {success[1]} and {success[2]} success" in readme
    assert f"in {metrics[0]['minutes']:.1f} and {metrics[1]['minutes']:.1f} minutes" in readme
    assert f"and {metrics[2]['minutes']:.1f} minutes" in readme
    timing = json.loads((ROOT / "benchmarks/results/main_job_speed.json").read_text())  # the compiled job, old vs new
    (old,), (new,) = timing["old"]["runs"], timing["new"]["runs"]
    assert timing["old"]["commit"].startswith("6f01a26") and timing["job"] == "examples/train_dair.py --seed 0"
    assert (
        f"seed 0 took {new['wall_seconds'] / 60:.1f} minutes ({new['train_steps_per_second']:.0f} env steps/s of "
        f"training) and reached {new['success_rate']:.2f} success, against {old['wall_seconds'] / 60:.1f} minutes "
        f"({old['train_steps_per_second']:.0f} steps/s) and {old['success_rate']:.2f} at commit 6f01a26"
    ) in readme
    assert f"steps ran compiled: {timing['ratio']:.2f}x shorter" in readme
    assert timing["system"]["cpu"] == "AMD EPYC" and timing["system"]["cpu_capability"] == "AVX2"


def test_report_of_several_studies_refuses_one_output_folder_for_all(tmp_path, capsys):
    from sb3_dair.study.__main__ import main

    paths = [str(ROOT / "studies" / f"{name}.yaml") for name in SUMMARY_STUDIES]
    assert main(["report", *paths, "--out", str(tmp_path)]) == 2
    assert "--out names one study's output folder" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_long_pilot_table_and_decision_are_the_committed_runs():
    """docs/results.md's pilot table: each schedule's curve, the decision rule's mean, the final and transfer figures
    are its run's files, and the schedule the rule picks is the one the long grid continues."""
    text = (ROOT / "docs" / "results.md").read_text()
    lines = text.split("<!-- long pilot table")[1].splitlines()
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines if line.startswith("| 0.")]
    pilot = load_study(ROOT / "studies" / "long_pilot.yaml")
    means = {}
    for schedule, samples, curve, mean, final, domination, transfer in rows:
        rate = schedule.split()[0]
        (run,) = [run for run in pilot.runs() if run.task.name == f"rearrange_2disc_ups{rate}"]
        result = json.loads((run.directory(ROOT / pilot.output_dir) / "result.json").read_text())
        successes = [point["success_rate"] for point in result["curve"]]
        assert curve == " / ".join(f"{value:.2f}" for value in successes)
        means[run.task.name] = sum(successes[-3:]) / 3
        assert mean == f"{means[run.task.name]:.2f}"
        assert f"{run.task.budget / 1e6:g}M" == samples or f"{run.task.budget // 1000}k" == samples
        assert final == f"{result['final']['success_rate']:.2f}"
        assert domination == f"{result['final']['domination_rate']:.2f}"
        assert transfer == f"{result['transfer']['1']['success_rate']:.2f}"
    assert len(rows) == 2
    readme = " ".join((ROOT / "README.md").read_text().split())
    finals = {row[0].split()[0]: row[4] for row in rows}
    assert f"at 0.125 updates per env sample (1.2M samples) it reached {finals['0.125']} success" in readme
    assert f"at 0.5 (300k samples) {finals['0.5']}." in readme
    winner = max(means, key=means.get)
    (continued,) = load_study(ROOT / "studies" / "long_rearrange.yaml").continues.values()
    assert continued == str(Path(pilot.output_dir) / "runs" / winner / "dair" / "seed0")


def planned_test_outcomes(study) -> dict:
    """The study's planned tests on its committed runs, by name."""
    return {result.test.name: result for result in run_planned_tests(study, collect(study, ROOT / study.output_dir))}


def test_the_long_grid_s_runs_and_planned_tests_quoted_in_the_readme():
    grid = load_study(ROOT / "studies" / "long_rearrange.yaml")
    rows, three_discs = {}, {}
    for name, label in (("dair", "DAIR"), ("attention", "Attention")):
        cells, finals, transfers = [], [], []
        for run in sorted((run for run in grid.runs() if run.method.name == name), key=lambda run: run.seed):
            result = json.loads((run.directory(ROOT / grid.output_dir) / "result.json").read_text())
            final = result["final"]
            assert result["status"] == "finished" and result["num_timesteps"] == run.task.budget
            assert final["episodes"] == 200
            values = (final["success_rate"], final["domination_rate"], final["conflict_rate"])
            cells.append(f"{values[0]:.3f} ({values[1]:.2f}, {values[2]:.2f})")
            finals.append(values)
            transfers.append(result["transfer"]["3"]["success_rate"])
        assert len(cells) == len(grid.seeds) == 3
        mean = [sum(column) / len(column) for column in zip(*finals, strict=True)]
        cells.append(f"{mean[0]:.2f} ({mean[1]:.2f}, {mean[2]:.2f})")
        rows[name] = f"| {label} | " + " | ".join(cells) + " |"
        three_discs[name] = sum(transfers) / len(transfers)
    text = (ROOT / "README.md").read_text()
    assert (
        "| success (domination, conflict) | seed 0 | seed 1 | seed 2 | mean |\n|---|---|---|---|---|\n"
        + "\n".join(rows.values())
        in text
    )
    readme = " ".join(text.split())
    outcomes = planned_test_outcomes(grid)
    assert all(result.status == "decided" and not result.shown for result in outcomes.values())
    success, domination = outcomes["success_higher"].p_value, outcomes["domination_lower"].p_value
    assert (
        "Neither test planned before the runs is significant at 0.05 "
        f"(DAIR's success higher: p = {success:.3f}; its domination lower: p = {domination:.3f})" in readme
    )
    assert three_discs["attention"] > three_discs["dair"]
    assert f"Attention's mean is higher ({three_discs['attention']:.2f} against {three_discs['dair']:.2f};" in readme


def table_after(lines: list[str], header: str) -> str:
    start = lines.index(header)
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[start:end])


def mean_curve_crossing(grid, method: str, level: float) -> int:
    """The first env step at which the seeds' mean learning-curve success reaches ``level`` (grid points only)."""
    successes: dict[int, list[float]] = {}
    for run in grid.runs():
        if run.method.name != method:
            continue
        with open(run.directory(ROOT / grid.output_dir) / "curve.csv", newline="") as file:
            for row in csv.DictReader(file):
                if int(row["num_timesteps"]) % grid.evaluation["curve_every"] == 0:
                    successes.setdefault(int(row["num_timesteps"]), []).append(float(row["success_rate"]))
    return next(step for step, values in sorted(successes.items()) if sum(values) / len(values) >= level)


def test_long_grid_reading_in_the_results_doc_is_the_committed_runs():
    grid = load_study(ROOT / "studies" / "long_rearrange.yaml")
    tables = (ROOT / grid.output_dir / "tables.md").read_text().splitlines()
    doc = (ROOT / "docs" / "results.md").read_text()
    for header in ("| method | runs | success |", "| method | M = 1 |"):
        (line,) = (line for line in tables if line.startswith(header))
        assert table_after(tables, line) in doc
    text = " ".join(doc.split())
    outcomes = planned_test_outcomes(grid)
    success, domination = outcomes["success_higher"].p_value, outcomes["domination_lower"].p_value
    assert (
        f"DAIR's success above Attention's, p = {success:.3f}; "
        f"DAIR's domination below Attention's, p = {domination:.3f}" in text
    )
    crossings = {
        (method, level): mean_curve_crossing(grid, method, level) / 1e6
        for method in ("dair", "attention")
        for level in (0.5, 0.8)
    }
    assert (
        f"passes 0.5 at {crossings['dair', 0.5]:g}M samples for DAIR and {crossings['attention', 0.5]:g}M for "
        f"Attention, and 0.8 at {crossings['dair', 0.8]:g}M for DAIR and {crossings['attention', 0.8]:g}M for Attention"
        in text
    )


def seeds_text(seeds):
    """``seed 0``, ``seeds 0 and 1``, ``seeds 0, 1 and 2``."""
    numbers = [str(seed) for seed in sorted(seeds)]
    return f"seed {numbers[0]}" if len(numbers) == 1 else f"seeds {', '.join(numbers[:-1])} and {numbers[-1]}"


def test_the_door_study_s_reading_in_the_docs_is_the_committed_runs():
    """The door study's table, planned tests and runs quoted in docs/results.md and the README are its run files'."""
    door = load_study(ROOT / "studies" / "long_door.yaml")
    runs = {}
    for run in door.runs():
        result = json.loads((run.directory(ROOT / door.output_dir) / "result.json").read_text())
        assert result["status"] == "finished"
        runs.setdefault(run.method.name, {})[run.seed] = result
    labels = {"dair": "DAIR", "attention": "Attention"}
    assert set(runs) == set(labels)
    results = [result for by_seed in runs.values() for result in by_seed.values()]
    # One sentence quotes them all while they agree; a run that differs would need a sentence of its own
    (success,) = {result["final"]["success_rate"] for result in results}
    (samples,) = {result["num_timesteps"] / 1e6 for result in results}
    (episodes,) = {result["final"]["episodes"] for result in results}
    which = " and ".join(f"{labels[method]} {seeds_text(by_seed)}" for method, by_seed in runs.items())
    untouched = " and ".join(
        f"{', '.join(str(by_seed[seed]['final']['untouched_episodes']) for seed in sorted(by_seed))} ({labels[method]})"
        for method, by_seed in runs.items()
    )
    doc = (ROOT / "docs" / "results.md").read_text()
    tables = (ROOT / door.output_dir / "tables.md").read_text().splitlines()
    (line,) = (line for line in tables if line.startswith("| method | runs | success |"))
    assert table_after(tables, line) in doc
    text = " ".join(doc.split())
    expected = (
        f"all {len(results)} of its runs ({which}) ended at {success:.2f} success on {episodes} episodes after "
        f"{samples:g}M samples, with neither robot touching anything in {untouched} of them"
    )
    assert expected in text, f"docs/results.md should say: {expected}"
    outcomes = planned_test_outcomes(door)
    assert all(result.status == "decided" and not result.shown for result in outcomes.values())
    success_p, domination_p = outcomes["success_higher"].p_value, outcomes["domination_lower"].p_value
    assert (
        f"on the door, DAIR's success above Attention's: p = {success_p:.3f}; "
        f"its domination below Attention's: p = {domination_p:.3f}" in text
    )
    readme = " ".join((ROOT / "README.md").read_text().split())
    expected = f"all {len(results)} runs ({which}) ended at {success:.2f} success after {samples:g}M samples"
    assert expected in readme, f"README.md should say: {expected}"


def finished_results(study) -> dict:
    """``{(method, seed): result}`` of the study's committed runs that have finished."""
    results = {}
    for run in study.runs():
        path = run.directory(ROOT / study.output_dir) / "result.json"
        if path.is_file() and (result := json.loads(path.read_text()))["status"] == "finished":
            results[run.method.name, run.seed] = result
    return results


def test_the_collision_study_s_finished_runs_quoted_in_the_docs():
    """Every finished run of the collision-penalty study is quoted in docs/results.md beside the same method and
    seed trained without the penalty (the long grid), from both runs' result.json."""
    collision = finished_results(load_study(ROOT / "studies" / "long_rearrange_collision.yaml"))
    without = finished_results(load_study(ROOT / "studies" / "long_rearrange.yaml"))
    labels = {"dair": "DAIR", "attention": "Attention"}

    def cell(result: dict) -> str:
        final = result["final"]
        return f"{final['success_rate']:.3f} ({final['conflict_rate']:.2f}, {final['contact_rate']:.3f})"

    runs = sorted(collision, key=lambda key: (list(labels).index(key[0]), key[1]))
    if runs:
        (episodes,) = {collision[key]["final"]["episodes"] for key in runs}
        (samples,) = {collision[key]["num_timesteps"] / 1e6 for key in runs}
        quoted = "; ".join(
            f"{labels[method]} seed {seed} {cell(collision[method, seed])} against {cell(without[method, seed])}"
            for method, seed in runs
        )
        expected = (
            f"Its finished runs, on {episodes} episodes after {samples:g}M samples, success (conflict, robot-robot "
            f"contact) with the penalty against the same seed without it: {quoted}."
        )
    else:  # the docs must not read as if some had
        expected = "None of its runs has finished yet."
    text = " ".join((ROOT / "docs" / "results.md").read_text().split())
    assert expected in text, f"docs/results.md should say: {expected}"
