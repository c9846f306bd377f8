"""The study runner: validation of study files, a tiny grid end to end on a real local Ray, resume from checkpoints
with the replay buffer, skipped finished runs and failed runs reported."""

import copy
import csv
import dataclasses
import json
import re
from pathlib import Path

import mujoco
import pytest
import torch as th
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_dair import CPU_ENV_ID, cpu_env_kwargs
from sb3_dair.study import StudyError, execute_run, load_study, parse_study, run_study, write_report
from sb3_dair.study.checkpoint import read_checkpoint
from sb3_dair.study.grid import pending_runs
from sb3_dair.study.methods import check_study
from sb3_dair.study.report import collect, curve_groups
from sb3_dair.study.run import _comparable, execute_run_safely
from sb3_dair.study.schema import PlannedTest
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.task_record import TASK_KEY

STUDIES = Path(__file__).resolve().parent.parent / "studies"

TINY = {
    "name": "tiny",
    "seeds": [0, 1],
    "checkpoint_every": 100,
    "training": {"n_envs": 1, "buffer_size": 2000, "batch_size": 32, "learning_starts": 60, "gradient_steps": 1},
    "resources": {"num_cpus": 2},
    "evaluation": {"episodes": 2, "curve_every": 100, "curve_episodes": 1},
    "methods": {
        "dair": {"algo": "dair", "embed_dim": 8},
        "sac_mlp": {"algo": "sac", "net_arch": [16]},
    },
    "tasks": {
        "rearrange": {
            "config": "point_rearrange",
            "n_objects": 2,
            "budget": 300,
            "curriculum": [{"n_objects": 1, "steps": 100}, {"n_objects": 2, "steps": 200}],
            "transfer_n_objects": [1, 3],
        }
    },
}
PLANNED = {"dair_above_mlp": {"task": "rearrange", "metric": "success_rate", "greater": "dair", "than": "sac_mlp"}}


def tiny(**changes):
    content = copy.deepcopy(TINY)
    content.update(changes)
    return parse_study(content)


def test_committed_study_files_are_valid():
    full = load_study(STUDIES / "cpu_repro.yaml")
    assert set(full.methods) == {"dair", "attention", "sac_mlp", "per_agent_sac_mlp", "maddpg"}
    assert len(full.seeds) >= 3 and {"rearrange_2disc", "push_door"} <= set(full.tasks)
    assert full.methods["attention"].settings["dair_coef"] == 0 and full.methods["dair"].settings["dair_coef"] > 0
    # every method gets the same training settings
    assert all(not method.training for method in full.methods.values())
    load_study(STUDIES / "smoke.yaml")
    search = load_study(STUDIES / "search_rearrange.yaml")
    utd = load_study(STUDIES / "search_rearrange_utd.yaml")  # step 2 changes the updates per transition only
    assert utd.training == {**search.training, "gradient_steps": 2 * search.training["gradient_steps"]}
    assert utd.methods == search.methods and utd.seeds == search.seeds and utd.evaluation == search.evaluation
    assert all(getattr(utd, name) == getattr(search, name) for name in ("resources", "input_scale", "checkpoint_every"))
    step1, step2 = search.tasks["rearrange_2disc"], utd.tasks["rearrange_2disc"]
    assert step2.curriculum[0] == step1.curriculum[0] and step2.env() == step1.env()
    sweep = load_study(STUDIES / "sweep_dair_coef.yaml")  # only dair_coef varies, over the 0.01-0.2 and 0
    assert {m.settings["dair_coef"] for m in sweep.methods.values()} == {0.0, 0.01, 0.05, 0.1, 0.2}
    assert all(
        m.algo == "dair"
        and m.settings == {**sweep.methods["coef_0"].settings, "dair_coef": m.settings["dair_coef"]}
        and not m.training
        for m in sweep.methods.values()
    )
    shared = ("training", "evaluation", "resources", "input_scale", "checkpoint_every")
    assert all(getattr(sweep, name) == getattr(full, name) for name in shared)
    assert sweep.tasks["rearrange_1disc"].env() == (CPU_ENV_ID, cpu_env_kwargs())  # the main job's task
    confirm = load_study(STUDIES / "confirm_dair_coef.yaml")  # the sweep's coef 0 and 0.05 on fresh seeds
    assert confirm.methods == {name: sweep.methods[name] for name in ("coef_0", "coef_0_05")}
    assert not set(confirm.seeds) & set(sweep.seeds)
    assert all(getattr(confirm, name) == getattr(sweep, name) for name in (*shared, "tasks"))
    # step 3 is the grid's task (a), budget and seed 0 with the informative reward, the one change
    informative = load_study(STUDIES / "search_rearrange_informative.yaml")
    assert informative.methods == search.methods and informative.seeds == (0,) and 0 in full.seeds
    assert all(getattr(informative, name) == getattr(full, name) for name in shared)
    step3, grid = informative.tasks["rearrange_2disc"], full.tasks["rearrange_2disc"]
    assert dataclasses.replace(step3, reward_type=None) == grid and step3.reward_type == "informative"
    for n_objects in (1, 2, 3):
        assert step3.env(n_objects) == (
            grid.env(n_objects)[0],
            {**grid.env(n_objects)[1], "reward_type": "informative"},
        )
    step3_run, grid_run = informative.runs()[0], next(r for r in full.runs() if r.key == informative.runs()[0].key)
    assert step3_run.settings() == {
        **grid_run.settings(),
        "task": {**grid_run.settings()["task"], "reward_type": "informative"},
    }
    assert "reward_type" not in grid_run.settings()["task"]  # runs recorded before the key existed stay valid
    split = load_study(STUDIES / "search_rearrange_split.yaml")  # step 4: the grid's task with another split only
    assert split.methods == search.methods and split.seeds == (0,)
    assert all(getattr(split, name) == getattr(full, name) for name in shared)
    assert dataclasses.replace(split.tasks["rearrange_2disc"], curriculum=grid.curriculum) == grid
    assert [stage.steps for stage in split.tasks["rearrange_2disc"].curriculum] == [100_000, 50_000]
    rates = load_study(STUDIES / "search_rearrange_lr.yaml")  # step 5: the grid's task with each method's rate only
    assert rates.tasks == {"rearrange_2disc": grid} and rates.seeds == (0,)
    assert all(getattr(rates, name) == getattr(full, name) for name in shared)
    for name, method in rates.methods.items():
        base = search.methods[name.split("_lr")[0]]
        assert dataclasses.replace(method, name=base.name, training={}) == base
        assert method.training == {"learning_rate": float(name.split("_lr")[1])} != {"learning_rate": 1e-3}
    extra = load_study(STUDIES / "cpu_repro_extra_seeds.yaml")  # the grid's DAIR and Attention runs on new seeds
    assert not set(extra.seeds) & set(full.seeds) and extra.tasks == {"rearrange_2disc": grid}
    for run in extra.runs():
        grid_run = next(r for r in full.runs() if (r.task.name, r.method.name) == (run.task.name, run.method.name))
        assert run.settings() == {**grid_run.settings(), "seed": run.seed}
    (one_disc,) = extra.planned_tests  # fixed before seeds 4-7 ran: on their runs only, after transfer to one disc
    assert one_disc == PlannedTest("one_disc_transfer", "rearrange_2disc", "success_rate", "dair", "attention",
                                   (4, 5, 6, 7), 0.05, evaluated_on=1)  # fmt: skip
    door = load_study(STUDIES / "search_door_sparse.yaml")  # step 6: the grid's task (b) with the sparse reward only
    assert door.methods == search.methods and door.seeds == (0,)
    assert all(getattr(door, name) == getattr(full, name) for name in shared)
    step6, grid_door = door.tasks["push_door"], full.tasks["push_door"]
    assert dataclasses.replace(step6, reward_type=None) == grid_door
    assert grid_door.env() == ("BimanualPointPushDoor-v0", {"reward_type": "informative"})
    assert step6.env() == ("BimanualPointPushDoor-v0", {"reward_type": "sparse"})
    door_run, grid_door_run = door.runs()[0], next(r for r in full.runs() if r.key == door.runs()[0].key)
    assert door_run.settings() == {
        **grid_door_run.settings(),
        "task": {**grid_door_run.settings()["task"], "reward_type": "sparse"},
    }
    budget = load_study(STUDIES / "search_door_budget.yaml")  # step 7: the grid's task (b) with twice its budget only
    assert budget.methods == search.methods and budget.seeds == (0,)
    assert all(getattr(budget, name) == getattr(full, name) for name in shared)
    assert dataclasses.replace(budget.tasks["push_door"], budget=grid_door.budget) == grid_door
    assert budget.tasks["push_door"].budget == 2 * grid_door.budget
    fetch = load_study(STUDIES / "fetch_stretch.yaml")  # DAIR and Attention as in the search, on the Fetch task
    assert fetch.methods == search.methods and all(getattr(fetch, name) == getattr(full, name) for name in shared)
    assert fetch.tasks["fetch_rearrange_1block"].env()[0] == "BimanualRearrange-v0"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "study: unknown key 'colour'"),
        ({"seeds": [0, 0]}, "seeds: must be distinct"),
        ({"seeds": "0"}, "seeds: must be a non-empty list of ints >= 0"),
        ({"input_scale": 0}, "input_scale: must be a number > 0"),
        ({"training": {"batch_size": 0}}, "training.batch_size: must be an int >= 1"),
        ({"training": {"learning_rate": "1e-3"}}, "training.learning_rate: must be a number > 0"),
        ({"training": {"lr": 0.1}}, "training: unknown key 'lr'"),
        ({"evaluation": {"deterministic": "yes"}}, "evaluation.deterministic: must be true or false"),
        ({"methods": {"dair": {"algo": "ppo"}}}, "methods.dair.algo: must be one of"),
        ({"methods": {"dair": {"algo": "sac", "embed_dim": 8}}}, "methods.dair: unknown key 'embed_dim'"),
        ({"methods": {"m": {"algo": "maddpg", "other_actions": "mine"}}}, "methods.m.other_actions: must be one of"),
        (
            {"tasks": {"rearrange": {**TINY["tasks"]["rearrange"], "reward_type": "shaped"}}},
            "tasks.rearrange.reward_type: must be one of ['sparse', 'informative', 'dense'], got 'shaped'",
        ),
        (
            {"tasks": {"rearrange": {**TINY["tasks"]["rearrange"], "demonstrations": -1}}},
            "tasks.rearrange.demonstrations: must be an int >= 0, got -1",
        ),
        (
            {
                "training": {**TINY["training"], "n_envs": 2},
                "tasks": {"rearrange": {**TINY["tasks"]["rearrange"], "demonstrations": 3}},
            },
            "tasks.rearrange.demonstrations: must be a multiple of n_envs (2 for method 'dair': the envs run whole "
            "episodes side by side), got 3",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "metric": "reward"}}},
            "planned_tests.t.metric: must be",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "greater": "ppo"}}},
            "planned_tests.t.greater: must be one of ['dair', 'sac_mlp'], got 'ppo'",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "than": "dair"}}},
            "planned_tests.t: 'greater' and 'than' must be two different methods",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "seeds": [0, 7]}}},
            "planned_tests.t.seeds: must be distinct seeds of the study",
        ),
        (
            {"planned_tests": {"t": {"task": "rearrange", "metric": "success_rate", "greater": "dair"}}},
            "planned_tests.t: missing required key 'than'",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "level": 0}}},
            "planned_tests.t.level: must be a number > 0",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "evaluated_on": 4}}},
            "planned_tests.t.evaluated_on: must be one of task 'rearrange''s transfer_n_objects [1, 3], got 4",
        ),
        (
            {"planned_tests": {"t": {**PLANNED["dair_above_mlp"], "evaluated_on": 1}}},
            "planned_tests.t.evaluated_on: method(s) ['sac_mlp'] cannot be evaluated on another object count",
        ),
    ],
)
def test_invalid_study_files_are_refused_with_the_path_of_the_problem(change, message):
    with pytest.raises(StudyError, match=re.escape(message)):
        tiny(**change)


def test_every_problem_is_reported_at_once_and_task_rules_are_checked():
    tasks = {
        "bad": {"config": "point_rearrange", "n_objects": 2, "budget": 300,
                "curriculum": [{"n_objects": 1, "steps": 100}, {"n_objects": 3, "steps": 100}]},
        "door": {"config": "point_push_door", "budget": 100, "n_objects": 2, "transfer_n_objects": [3]},
        "nope": {"config": "fetch_everything", "budget": -1},
    }  # fmt: skip
    with pytest.raises(StudyError) as error:
        tiny(tasks=tasks, seeds=[-1])
    text = str(error.value)
    for expected in (
        "seeds: must be a list of ints >= 0",
        "tasks.bad.curriculum: the last stage must have the task's n_objects (2)",
        "tasks.bad.curriculum: the stages' steps add up to 200, not the budget 300",
        "tasks.door.n_objects: configuration 'point_push_door' has a fixed number of objects",
        "tasks.door.transfer_n_objects: configuration 'point_push_door' has a fixed number of objects",
        "tasks.nope.config: must be one of",
        "tasks.nope.budget: must be an int >= 1",
    ):
        assert expected in text, (expected, text)


def test_study_files_are_never_executed(tmp_path):
    path = tmp_path / "evil.yaml"
    path.write_text("name: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(StudyError, match="not valid YAML"):
        load_study(path)


def _read_csv(path):
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def test_a_study_extends_another_with_only_what_differs(tmp_path):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({**TINY, "planned_tests": PLANNED}))
    child = {"extends": "base.yaml", "name": "child", "seeds": [3], "training": {"gradient_steps": 2}}
    (tmp_path / "child.yaml").write_text(yaml.safe_dump(child))
    base, study = load_study(tmp_path / "base.yaml"), load_study(tmp_path / "child.yaml")
    assert study.training == {**base.training, "gradient_steps": 2}  # merged key by key
    assert study.seeds == (3,) and study.methods == base.methods and study.tasks == base.tasks
    assert study.evaluation == base.evaluation and study.resources == base.resources
    # neither the other study's results folder nor its hypotheses are taken over
    assert study.output_dir == "results/child" and study.planned_tests == () and base.planned_tests


@pytest.mark.parametrize(
    ("child", "message"),
    [
        ({"extends": "base.yaml"}, "a study that extends another needs its own 'name'"),
        ({"extends": 5, "name": "c"}, "extends: must be the path of another study file, got 5"),
        ({"extends": "nope.yaml", "name": "c"}, "study file not found: .*nope.yaml \\(extended by .*child.yaml\\)"),
        ({"extends": "child.yaml", "name": "c"}, "the studies extend each other in a cycle"),
        ({"extends": "base.yaml", "name": "c", "training": {"lr": 1}}, "training: unknown key 'lr'"),
    ],
)
def test_a_bad_extension_is_refused_with_its_reason(tmp_path, child, message):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(TINY))
    (tmp_path / "child.yaml").write_text(yaml.safe_dump(child))
    with pytest.raises(StudyError, match=message):
        load_study(tmp_path / "child.yaml")


def test_tiny_study_runs_end_to_end_on_ray(tmp_path):
    study = tiny(planned_tests=PLANNED)
    results = run_study(study, tmp_path)
    assert [r["status"] for r in results] == ["finished"] * 4
    for result in results:
        folder = tmp_path / "runs" / "rearrange" / result["method"] / f"seed{result['seed']}"
        assert result["num_timesteps"] == 300 and result["budget"] == 300
        assert {"model.zip", "result.json", "curve.csv", "metrics.csv"} <= {p.name for p in folder.iterdir()}
        assert not (folder / "checkpoint").exists()  # replay buffers are removed once the run is finished
        # every model records its task, stock SB3 SAC's too, so that evaluate can refuse it on another one
        assert ModelFile.open(folder / "model.zip").raw[TASK_KEY]["env_id"] == CPU_ENV_ID
        curve = _read_csv(folder / "curve.csv")
        assert [int(row["num_timesteps"]) for row in curve] == [100, 200, 300]
        assert 0.0 <= float(curve[-1]["success_rate"]) <= 1.0
        # each curve point says how many discs end on their goals, each disc apart in result.json
        assert 0.0 <= float(curve[-1]["goals_reached"]) <= 1.0
        assert len(result["curve"][-1]["goals_reached_by_region"]) == 2
        metrics = {int(row["n_objects"]): row for row in _read_csv(folder / "metrics.csv")}
        if result["method"] == "dair":  # curriculum 1 -> 2 discs, then evaluated on 1 and 3 discs
            assert [s["n_objects"] for s in result["stages"]] == [1, 2] and (folder / "stage1.zip").is_file()
            assert [int(row["stage"]) for row in curve] == [1, 2, 2]
            assert set(metrics) == {1, 2, 3} and result["transfer"]["3"]["episodes"] == 2
        else:  # the MLP trains on the target count for the whole budget and cannot transfer
            assert result["stages"] == [{"n_objects": 2, "steps": 300}]
            assert set(metrics) == {2} and result["transfer"] == {"1": None, "3": None}
        for key in ("success_rate", "domination_rate", "conflict_rate", "contact_rate", "finish_steps"):
            assert key in result["final"]
        # what else the numbers depend on: the versions and the CPU's instruction set
        system = json.loads((folder / "result.json").read_text())["system"]
        assert system["PyTorch"] == th.__version__ and system["mujoco"] == mujoco.__version__
        assert system["cpu_capability"] == th.backends.cpu.get_cpu_capability() and system["cpu"]
    report = write_report(study, tmp_path)
    tables = report["tables"].read_text()
    assert "| dair | 2/2 |" in tables and "| sac_mlp | 2/2 |" in tables and "(n=2)" in tables
    assert "n/a (input width fixed)" in tables and "M = 3" in tables
    # two runs against two: decided on all four, the smallest p-value this design allows is 1/6
    assert "| `dair_above_mlp` | rearrange | success: dair > sac_mlp | 0, 1 | 4/4 |" in tables and "| 0.167 |" in tables
    assert [p.name for p in report["curves"]] == ["curves_rearrange.png"]
    assert report["curves"][0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(_read_csv(report["summary"])) == 4


class Interrupt(BaseCallback):
    """Stops the process-like way a kill would: raises once the run has written a checkpoint past ``after`` steps."""

    def __init__(self, folder, after):
        super().__init__()
        self.folder, self.after = folder, after

    def _on_step(self):
        state = read_checkpoint(self.folder)
        if state is not None and state["num_timesteps"] >= self.after:
            raise KeyboardInterrupt
        return True


def test_an_interrupted_run_resumes_from_its_checkpoint_with_its_replay_buffer(tmp_path):
    study = tiny(methods={"dair": {"algo": "dair", "embed_dim": 8}}, seeds=[0])
    run = study.runs()[0]
    folder = run.directory(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, tmp_path, callbacks=[Interrupt(folder / "checkpoint", after=200)], verbose=0)
    state = read_checkpoint(folder / "checkpoint")
    assert state["num_timesteps"] == 200 and state["stage"] == 1 and not (folder / "result.json").exists()
    checkpoint = folder / "checkpoint" / state["directory"]
    assert {p.name for p in checkpoint.iterdir()} == {"model.zip", "replay_buffer.pkl"}
    curve_before = state["curve"]
    # the report says how far the interrupted run got instead of calling it missing, and draws its curve so far
    report = write_report(study, tmp_path)
    tables = report["tables"].read_text()
    assert [p.name for p in report["curves"]] == ["curves_rearrange.png"]
    rows = collect(study, tmp_path)
    (line,) = curve_groups(study, rows, "rearrange")["dair, unfinished"]
    assert line["success_rate"][:, 0].tolist() == [point["num_timesteps"] for point in state["curve"]]
    last = f"{curve_before[-1]['success_rate']:.2f}"
    assert f"dair seed 0: unfinished (checkpoint at 200 of 300 env steps; last learning-curve success {last})" in tables
    assert "| dair | 0/1 |" in tables
    summary = _read_csv(tmp_path / "summary.csv")
    assert summary[0]["status"] == "unfinished" and summary[0]["num_timesteps"] == "200"

    result = execute_run(run, tmp_path, verbose=0)
    # Stage 2 had collected 100 transitions (steps 101-200) into its fresh replay buffer when the run stopped
    assert result["resumes"] == [{"num_timesteps": 200, "replay_buffer_size": 100 // study.training["n_envs"]}]
    assert result["num_timesteps"] == 300
    assert result["curve"][: len(curve_before)] == curve_before and result["curve"][-1]["num_timesteps"] == 300
    assert list(curve_groups(study, collect(study, tmp_path), "rearrange")) == ["dair"]

    # A finished run is skipped: nothing is trained or rewritten
    stamp = (folder / "result.json").stat().st_mtime_ns
    assert execute_run(run, tmp_path, verbose=0) == result
    assert (folder / "result.json").stat().st_mtime_ns == stamp


def test_a_run_repeats_bit_for_bit_on_the_same_machine(tmp_path):
    """The same run twice on one machine: the same learning curve, final criteria, transfer and weights; only the
    wall times differ (across CPUs float results need not agree: docs/preset_search.md, step 7)."""
    study = tiny(methods={"dair": {"algo": "dair", "embed_dim": 8}}, seeds=[0])
    run = study.runs()[0]
    first, second = (execute_run(run, tmp_path / name, verbose=0) for name in ("first", "second"))

    def without_wall_time(curve):
        return [{key: value for key, value in point.items() if key != "train_seconds"} for point in curve]

    assert without_wall_time(first["curve"]) == without_wall_time(second["curve"])
    assert first["final"] == second["final"] and first["transfer"] == second["transfer"]
    weights = [
        load_from_zip_file(run.directory(tmp_path / name) / "model.zip", load_data=False)[1]["policy"]
        for name in ("first", "second")
    ]
    assert weights[0].keys() == weights[1].keys()
    assert all(th.equal(weights[0][key], weights[1][key]) for key in weights[0])


def test_scripted_demonstrations_start_every_stage_count_in_its_budget_and_are_not_repeated_on_resume(tmp_path):
    task = {**TINY["tasks"]["rearrange"], "demonstrations": 2}  # 1 disc: 30-step episodes; 2 discs: 60
    study = tiny(methods={"dair": {"algo": "dair", "embed_dim": 8}}, seeds=[0], tasks={"rearrange": task},
                 checkpoint_every=50)  # fmt: skip
    run = study.runs()[0]
    assert run.settings()["task"]["demonstrations"] == 2
    # without them the key is absent, so that the runs recorded before it existed are still recognised
    assert "demonstrations" not in tiny().runs()[0].settings()["task"]
    folder = run.directory(tmp_path)
    with pytest.raises(KeyboardInterrupt):  # stage 2: demonstrations to 220 steps, a checkpoint at 250
        execute_run(run, tmp_path, callbacks=[Interrupt(folder / "checkpoint", after=250)], verbose=0)
    result = execute_run(run, tmp_path, verbose=0)
    assert result["resumes"][0]["num_timesteps"] == 250
    assert [(d["stage"], d["episodes"], d["env_steps"]) for d in result["demonstrations"]] == [(1, 2, 60), (2, 2, 120)]
    assert result["num_timesteps"] == 300 and [point["num_timesteps"] for point in result["curve"]] == [100, 300]

    too_many = tiny(tasks={"rearrange": {**task, "demonstrations": 4}}, seeds=[0])
    message = "tasks.rearrange.demonstrations: 4 episodes of 30 steps do not fit in the stage's 100 env steps"
    with pytest.raises(StudyError, match=re.escape(f"task rearrange, method dair, stage 1: {message}")):
        check_study(too_many)  # before any run of a grid starts
    with pytest.raises(ValueError, match=re.escape(message)):  # and a run started on its own
        execute_run(too_many.runs()[0], tmp_path / "too_many", verbose=0)


def test_a_failed_run_is_recorded_and_reported(tmp_path):
    study = tiny(seeds=[0], planned_tests=PLANNED)
    good, _ = study.runs()
    broken = copy.deepcopy(good)
    object.__setattr__(broken.method, "settings", {**broken.method.settings, "embed_dim": 0})  # past validation
    failure = execute_run_safely(broken, tmp_path, verbose=0)
    assert failure["status"] == "failed" and "Error" in failure["error"]
    assert json.loads((broken.directory(tmp_path) / "failed.json").read_text())["status"] == "failed"
    tables = write_report(study, tmp_path)["tables"].read_text()
    assert "| dair | 0/1 |" in tables and "dair seed 0: failed" in tables
    assert "sac_mlp seed 0: missing" in tables
    assert "undecided: dair seed 0 is failed" in tables  # a failed run is not dropped from a planned test


def test_cli_validate(tmp_path, capsys):
    from sb3_dair.study.__main__ import main

    assert main(["validate", str(STUDIES / "smoke.yaml")]) == 0
    assert "valid; 4 runs" in capsys.readouterr().out
    planned = tmp_path / "planned.yaml"
    planned.write_text(yaml.safe_dump({**TINY, "planned_tests": PLANNED}))
    assert main(["validate", str(planned)]) == 0
    assert "valid; 4 runs (1 tasks x 2 methods x 2 seeds); 1 planned test(s)" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**TINY, "methods": {"dair": {"algo": "dair", "embed_dim": 8, "depth": 3}}}))
    assert main(["validate", str(bad)]) == 2
    assert "methods.dair: unknown key 'depth'" in capsys.readouterr().err
    # a seed the study does not have is refused before any model is built or Ray started
    assert main(["run", str(planned), "--out", str(tmp_path / "out"), "--seeds", "7"]) == 2
    assert "seeds: [7] are not seeds of study 'tiny' (its seeds: [0, 1])" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_task_configurations():
    from bimanual_gym.configs import config_kwargs, point_rearrange_kwargs
    from sb3_dair import cpu_env_kwargs

    # Overrides of the CPU task update its scene one level deep and leave the study's geometry untouched
    wider = cpu_env_kwargs(n_objects=2, scene_kwargs=dict(object_radius=0.2))
    assert wider["scene_kwargs"] == {**point_rearrange_kwargs(2)["scene_kwargs"], "object_radius": 0.2}
    assert point_rearrange_kwargs(2)["scene_kwargs"]["object_radius"] == 0.12
    env_id, kwargs = config_kwargs("point_push_door")
    assert env_id == "BimanualPointPushDoor-v0" and kwargs == {"reward_type": "informative"}
    with pytest.raises(ValueError, match="fixed number of objects"):
        config_kwargs("point_push_door", 2)
    with pytest.raises(ValueError, match="unknown task configuration"):
        config_kwargs("fetch_everything")
    with pytest.raises(ValueError, match="n_objects must be an int >= 1"):
        point_rearrange_kwargs(0)
    import gymnasium as gym

    # The Fetch stretch task: the point Rearrange's CPU scene with Fetch robots and the paper's 50 steps per block
    env_id, kwargs = config_kwargs("fetch_rearrange", 2)
    assert env_id == "BimanualRearrange-v0" and kwargs["n_objects"] == 2 and kwargs["steps_per_object"] == 50
    assert kwargs["scene_kwargs"] == point_rearrange_kwargs(2)["scene_kwargs"]
    assert gym.make(env_id, **kwargs).spec.max_episode_steps == 100


def test_a_run_stopped_after_training_is_evaluated_without_training_again(tmp_path, monkeypatch):
    import sb3_dair.study.run as run_module

    study = tiny(methods={"sac_mlp": {"algo": "sac", "net_arch": [16]}}, seeds=[0])
    run = study.runs()[0]
    finish = run_module._finish

    def stop(*args, **kwargs):
        raise KeyboardInterrupt  # killed during the final evaluation

    monkeypatch.setattr(run_module, "_finish", stop)
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, tmp_path, verbose=0)
    state = read_checkpoint(run.directory(tmp_path) / "checkpoint")
    assert state["num_timesteps"] == 300 and state["stage_complete"]
    monkeypatch.setattr(run_module, "_finish", finish)
    result = execute_run(run, tmp_path, verbose=0)
    assert result["status"] == "finished" and result["num_timesteps"] == 300 and result["resumes"] == []
    assert [row["num_timesteps"] for row in result["curve"]] == [100, 200, 300]


def test_a_run_is_never_resumed_or_skipped_under_changed_settings(tmp_path):
    mlp = {"sac_mlp": {"algo": "sac", "net_arch": [16]}}
    run = tiny(methods=mlp, seeds=[0]).runs()[0]
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, tmp_path, callbacks=[Interrupt(run.directory(tmp_path) / "checkpoint", after=100)], verbose=0)
    changed_study = tiny(methods={"sac_mlp": {"algo": "sac", "net_arch": [32]}}, seeds=[0])
    with pytest.raises(ValueError, match=r"was made with other settings \(changed: method\)"):
        execute_run(changed_study.runs()[0], tmp_path, verbose=0)
    tables = write_report(changed_study, tmp_path)["tables"].read_text()
    assert "sac_mlp seed 0: stale (its checkpoint was made with other settings)" in tables
    execute_run(run, tmp_path, verbose=0)
    # checkpoint_every does not change the result: the finished run is skipped
    assert execute_run(tiny(methods=mlp, seeds=[0], checkpoint_every=50).runs()[0], tmp_path, verbose=0)["resumes"]
    tasks = copy.deepcopy(TINY["tasks"])
    tasks["rearrange"]["transfer_n_objects"] = [4]
    with pytest.raises(ValueError, match=r"changed: task"):
        execute_run(tiny(methods=mlp, seeds=[0], tasks=tasks).runs()[0], tmp_path, verbose=0)


def test_a_resumed_grid_submits_the_runs_it_had_started_first(tmp_path):
    study = tiny(methods={"dair": {"algo": "dair", "embed_dim": 8}, "sac_mlp": {"algo": "sac", "net_arch": [16]}})
    started = next(run for run in study.runs() if (run.seed, run.method.name) == (1, "sac_mlp"))
    with pytest.raises(KeyboardInterrupt):
        execute_run(
            started, tmp_path, callbacks=[Interrupt(started.directory(tmp_path) / "checkpoint", 100)], verbose=0
        )
    order = [(run.seed, run.method.name) for run in pending_runs(study, tmp_path)]
    assert order == [(1, "sac_mlp"), (0, "dair"), (0, "sac_mlp"), (1, "dair")]
    # a checkpoint of other settings is not resumed (the run would refuse it): that run keeps its grid place
    changed = tiny(methods={"dair": {"algo": "dair", "embed_dim": 8}, "sac_mlp": {"algo": "sac", "net_arch": [32]}})
    assert [(run.seed, run.method.name) for run in pending_runs(changed, tmp_path)] == [
        (0, "dair"), (0, "sac_mlp"), (1, "dair"), (1, "sac_mlp"),
    ]  # fmt: skip


def test_table_cells_give_a_spread_only_where_there_is_one():
    from sb3_dair.study.report import cell

    assert cell([None, float("nan")]) == "- (n=0)"
    assert cell([0.08, None]) == "0.08 (n=1)"  # one run: no std, no interval (not "± 0.00")
    two = cell([0.2, 0.4])
    assert two.startswith("0.30 ± 0.10 [") and two.endswith("(n=2)")


def test_pending_runs_go_seed_by_seed_and_skip_finished_ones(tmp_path):
    tasks = {**TINY["tasks"], "door": {"config": "point_push_door", "budget": 300}}
    study = tiny(tasks=tasks)
    first = study.runs()[0]
    directory = first.directory(tmp_path)
    directory.mkdir(parents=True)
    finished = {"status": "finished", "run_settings": _comparable(first.settings())}
    (directory / "result.json").write_text(json.dumps(finished))
    order = [(run.seed, run.task.name, run.method.name) for run in pending_runs(study, tmp_path)]
    # a grid stopped halfway has every method of every task for the seeds it reached
    assert order == [
        (0, "rearrange", "sac_mlp"), (0, "door", "dair"), (0, "door", "sac_mlp"),
        (1, "rearrange", "dair"), (1, "rearrange", "sac_mlp"), (1, "door", "dair"), (1, "door", "sac_mlp"),
    ]  # fmt: skip
    # a part of the grid, for a machine or session with time for only that much
    only_seed_1 = [(run.seed, run.task.name, run.method.name) for run in pending_runs(study, tmp_path, seeds=[1])]
    assert only_seed_1 == order[3:]
    with pytest.raises(StudyError, match=re.escape("seeds: [2, 5] are not seeds of study 'tiny' (its seeds: [0, 1])")):
        pending_runs(study, tmp_path, seeds=[0, 2, 5])
    # one method or one task of the grid, e.g. the run that must wait for another study's run it continues
    only_door_dair = pending_runs(study, tmp_path, methods=["dair"], tasks=["door"])
    assert [(run.seed, run.task.name, run.method.name) for run in only_door_dair] == [
        (0, "door", "dair"),
        (1, "door", "dair"),
    ]
    with pytest.raises(StudyError, match=re.escape("methods: ['maddpg'] are not methods of study 'tiny'")):
        pending_runs(study, tmp_path, methods=["dair", "maddpg"])
    its_tasks = "(its tasks: ['rearrange', 'door'])"
    with pytest.raises(StudyError, match=re.escape(f"tasks: ['box'] are not tasks of study 'tiny' {its_tasks}")):
        pending_runs(study, tmp_path, tasks=["box"])
