"""Runs that survive a machine change: a study run whose local checkpoint is gone resumes warm from its slim
checkpoint (``resume.ckpt``), with the recorded weights, optimiser states and counters, a replay buffer refilled by
the policy, and the warm resume recorded and marked in the report; the slim file of a CPU-sized DAIR model stays
under 1.5 MB; a slim file of other settings, or one that is not a slim checkpoint, is refused."""

import copy
import io
import json
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_dair.study import StudyError, execute_run, load_study, parse_study, write_report
from sb3_dair.study.continuation import extension_problems, with_continues_resolved
from sb3_dair.study.methods import build_model
from sb3_dair.study.report import collect, warm_resume_marks
from sb3_dair.study.schema import SCHEDULE_FIELDS
from sb3_dair.study.slim_checkpoint import (
    MOMENT_DTYPE,
    SLIM_FILE,
    load_slim_checkpoint,
    save_slim_checkpoint,
    target_networks,
)

STUDIES = Path(__file__).resolve().parent.parent / "studies"
#: bfloat16 rounded to nearest: within half its precision (8 significant bits)
BFLOAT16_RTOL = 2**-8
LEARNING_STARTS = 60
STUDY = {
    "name": "warm",
    "seeds": [0],
    "checkpoint_every": 100,
    "training": {"n_envs": 1, "buffer_size": 2000, "batch_size": 32, "learning_starts": LEARNING_STARTS,
                 "gradient_steps": 1},
    "resources": {"num_cpus": 1},
    "evaluation": {"episodes": 2, "curve_every": 100, "curve_episodes": 1},
    "methods": {"dair": {"algo": "dair", "embed_dim": 8}},
    "tasks": {"rearrange": {"config": "point_rearrange", "n_objects": 2, "budget": 300, "transfer_n_objects": [1],
                            "curriculum": [{"n_objects": 1, "steps": 100}, {"n_objects": 2, "steps": 200}]}},
}  # fmt: skip


def study(**changes):
    return parse_study({**copy.deepcopy(STUDY), **changes})


class Stop(BaseCallback):
    """Stops the run the way a kill or the end of a session would, at the first step after ``steps`` (checkpoints are
    written at the end of a step's rollout, before the next step)."""

    def __init__(self, steps):
        super().__init__()
        self.steps = steps

    def _on_step(self):
        if self.num_timesteps > self.steps:
            raise KeyboardInterrupt
        return True


class PolicyActionRecorder(BaseCallback):
    """Records the model as training starts and, at every env step, the step count, the update count and whether the
    action stored is the policy's: the sample the policy draws for the step's observation from the torch generator
    state the step began with (a rollout is one step here: one env, ``train_freq`` 1). A uniform random action, as
    SB3 takes before ``learning_starts``, is not."""

    def __init__(self):
        super().__init__()
        self.at_start = None
        self.steps = []

    def _on_training_start(self):
        if self.at_start is None:
            model = self.model
            optimizers = {name: model.get_parameters()[name] for name in ("actor.optimizer", "critic.optimizer")}
            self.at_start = copy.deepcopy({"policy": model.policy.state_dict(), **optimizers,
                                           "log_ent_coef": model.log_ent_coef.detach()})  # fmt: skip

    def _on_rollout_start(self):
        self.rng = th.get_rng_state()

    def _on_step(self):
        model, after = self.model, th.get_rng_state()
        th.set_rng_state(self.rng)
        action, _ = model.predict(model._last_obs, deterministic=False)  # the observation the step acted on
        th.set_rng_state(after)
        is_policy = np.array_equal(model.policy.scale_action(action), self.locals["buffer_actions"])
        self.steps.append((model.num_timesteps, model._n_updates, is_policy))
        return True


def assert_moments_close(optimizer_state, reference, rtol):
    """The same optimiser steps, and Adam moments within ``rtol`` (relative) of ``reference``'s."""
    assert optimizer_state["state"].keys() == reference["state"].keys()
    for index, entry in reference["state"].items():
        assert th.equal(optimizer_state["state"][index]["step"], entry["step"])
        for key in ("exp_avg", "exp_avg_sq"):
            moment = optimizer_state["state"][index][key].float()
            th.testing.assert_close(moment, entry[key].float(), rtol=rtol, atol=1e-38 if rtol else 0)


def read_slim_file(path):
    """``state.json`` and ``tensors.pt`` of a slim checkpoint, read as any reader would: JSON and weights only."""
    with zipfile.ZipFile(path) as file:
        assert sorted(file.namelist()) == ["state.json", "tensors.pt"]
        meta = json.loads(file.read("state.json"))
        tensors = th.load(io.BytesIO(file.read("tensors.pt")), weights_only=True)
    return meta, tensors


def interrupted_run(tmp_path, after):
    """The tiny study's run, stopped after its checkpoints at ``after`` steps, and its folder."""
    run = study().runs()[0]
    with pytest.raises(KeyboardInterrupt):
        execute_run(run, tmp_path, callbacks=[Stop(after)], verbose=0)
    return run, run.directory(tmp_path)


def test_a_run_without_its_local_checkpoint_resumes_warm_from_its_slim_checkpoint(tmp_path, capsys):
    run, folder = interrupted_run(tmp_path, after=200)
    meta, slim = read_slim_file(folder / SLIM_FILE)
    assert meta["num_timesteps"] == 200 and meta["state"]["stage"] == 1 and not meta["state"]["stage_complete"]
    assert not any(key.startswith("critic_target.") for key in slim["policy"])  # rebuilt from the critic
    # The slim checkpoint is the full one of the same step without the replay buffer: the same weights and counters,
    # the optimisers' moments in bfloat16
    (full_dir,) = (folder / "checkpoint").glob("ckpt-*")
    data, params, variables = load_from_zip_file(full_dir / "model.zip")
    assert (meta["n_updates"], meta["episode_num"]) == (data["_n_updates"], data["_episode_num"]) and data["_n_updates"]
    assert all(th.equal(value, params["policy"][key]) for key, value in slim["policy"].items())
    for name in ("actor.optimizer", "critic.optimizer", "ent_coef_optimizer"):
        assert slim["optimizers"][name]["state"][0]["exp_avg"].dtype == MOMENT_DTYPE
        assert_moments_close(slim["optimizers"][name], params[name], rtol=BFLOAT16_RTOL)
    assert th.equal(slim["variables"]["log_ent_coef"], variables["log_ent_coef"])

    tables_here = write_report(run.study, tmp_path)["tables"].read_text()
    assert "would resume warm" not in capsys.readouterr().out
    shutil.rmtree(folder / "checkpoint")  # a new machine: only the committed results folder is there
    rows = collect(run.study, tmp_path)
    assert rows[0]["status"] == "unfinished" and rows[0]["checkpoint"] == "slim" and rows[0]["num_timesteps"] == 200
    tables = write_report(run.study, tmp_path)["tables"].read_text()
    # The committed tables read the same on every machine: they do not depend on the local checkpoint
    assert tables == tables_here
    assert "dair seed 0: unfinished (checkpoint at 200 of 300 env steps; last" in tables
    assert "would resume warm from resume.ckpt: rearrange/dair/seed0" in capsys.readouterr().out

    recorder = PolicyActionRecorder()
    result = execute_run(run, tmp_path, callbacks=[recorder], verbose=0)
    # It goes on from the slim checkpoint's step, not from zero, with its weights and optimiser states
    assert recorder.steps[0][0] == 201 and result["num_timesteps"] == 300 and result["resumes"] == []
    assert result["curve"][:2] == meta["state"]["curve"] and result["curve"][-1]["num_timesteps"] == 300
    start = recorder.at_start
    assert all(th.equal(start["policy"][key], value) for key, value in slim["policy"].items())
    for key, value in start["policy"].items():
        if key.startswith("critic_target."):
            assert th.equal(value, start["policy"][key.replace("critic_target.", "critic.", 1)])
    for name in ("actor.optimizer", "critic.optimizer"):
        assert start[name]["state"][0]["exp_avg"].dtype == th.float32
        assert_moments_close(start[name], slim["optimizers"][name], rtol=0)  # exactly the file's, in float32
    assert th.equal(start["log_ent_coef"], slim["variables"]["log_ent_coef"])
    # The empty replay buffer is refilled by the policy for learning_starts steps without updates, then updates go on
    refill = [step for step in recorder.steps if step[0] <= 200 + LEARNING_STARTS]
    assert len(refill) == LEARNING_STARTS and all(is_policy for _, _, is_policy in recorder.steps)
    assert {updates for _, updates, _ in refill} == {meta["n_updates"]}
    assert recorder.steps[-1][1] == meta["n_updates"] + (300 - 200 - LEARNING_STARTS - 1)  # one update per step
    # result.json records it; the finished run keeps no checkpoint of either kind
    (warm,) = result["warm_resumes"]
    assert warm == json.loads((folder / "result.json").read_text())["warm_resumes"][0]
    assert (warm["step"], warm["n_updates"], warm["refill_steps"]) == (200, meta["n_updates"], LEARNING_STARTS)
    assert warm["reason"].startswith(f"no local checkpoint (new machine): resumed from {SLIM_FILE}, replay buffer "
                                     f"refilled by the policy for {LEARNING_STARTS} env steps")  # fmt: skip
    assert not (folder / SLIM_FILE).exists() and not (folder / "checkpoint").exists()
    # the report marks it: in the table, in a footnote, and on the curves
    report = write_report(run.study, tmp_path)
    tables = report["tables"].read_text()
    assert "| dair † | 1/1 |" in tables
    assert (f"† Warm resumes (no local checkpoint, e.g. a new machine: resumed from the slim checkpoint with an "
            f"empty replay buffer): dair seed 0 (finished) at 200 env steps, replay buffer refilled by the policy for "
            f"{LEARNING_STARTS} env steps.") in tables  # fmt: skip
    assert warm_resume_marks(run.study, collect(run.study, tmp_path), "rearrange") == {"dair": [200]}
    assert report["curves"][0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_slim_checkpoint_of_a_cpu_sized_dair_model_is_at_most_1_5_mb(tmp_path):
    """cpu_repro's DAIR (cpu_preset: 64-d encoders) on 2 discs, after some updates (Adam has moments then)."""
    run = next(run for run in load_study(STUDIES / "cpu_repro.yaml").runs() if run.method.name == "dair")
    training = {**run.training, "buffer_size": 2_000, "learning_starts": 240}  # whole 60-step episodes
    env_id, kwargs = run.task.env()
    envs = [make_vec_env(env_id, n_envs=4, seed=seed, env_kwargs=kwargs) for seed in (0, 1)]
    models = [build_model(run.method, training, run.study.input_scale, env, seed) for seed, env in enumerate(envs)]
    models[0].learn(320)
    size = save_slim_checkpoint(models[0], tmp_path / SLIM_FILE, {"stage": 1})
    assert size == (tmp_path / SLIM_FILE).stat().st_size <= 1_500_000
    models[0].save(tmp_path / "model.zip")
    assert size < 0.5 * (tmp_path / "model.zip").stat().st_size
    assert load_slim_checkpoint(models[1], tmp_path / SLIM_FILE) == {"stage": 1, "num_timesteps": 320}
    weights = [model.policy.actor.state_dict() for model in models]
    assert all(th.equal(weights[0][key], weights[1][key]) for key in weights[0])


METHODS = [{"algo": "dair", "embed_dim": 8}, {"algo": "sac", "net_arch": [16]},
           {"algo": "per_agent_sac", "net_arch": [16]}, {"algo": "maddpg", "net_arch": [16]}]  # fmt: skip


@pytest.mark.parametrize("method", METHODS, ids=lambda method: method["algo"])
def test_every_algorithm_s_slim_checkpoint_loads_into_a_model_built_afresh(tmp_path, method):
    run = study(methods={"method": method}).runs()[0]
    env_id, kwargs = run.task.env()
    envs = [make_vec_env(env_id, seed=seed, env_kwargs=kwargs) for seed in (0, 1)]
    models = [build_model(run.method, run.training, run.study.input_scale, env, seed) for seed, env in enumerate(envs)]
    models[0].learn(100)  # 40 updates
    save_slim_checkpoint(models[0], tmp_path / SLIM_FILE, {})
    load_slim_checkpoint(models[1], tmp_path / SLIM_FILE)
    saved, loaded = (model.get_parameters() for model in models)
    targets = {"critic_target"} | ({"actor_target"} if method["algo"] == "maddpg" else set())
    assert set(target_networks(models[1])) == targets
    for key in saved["policy"]:
        name, _, rest = key.partition(".")
        online = f"{name.removesuffix('_target')}.{rest}"  # a target network is its online network's copy
        assert th.equal(loaded["policy"][key], saved["policy"][online]), key
    for name in set(saved) - {"policy"}:
        assert_moments_close(loaded[name], saved[name], rtol=BFLOAT16_RTOL)
    counters = ("num_timesteps", "_n_updates", "_episode_num", "learning_starts")
    assert [getattr(models[1], key) for key in counters] == [getattr(models[0], key) for key in counters]
    if method["algo"] != "maddpg":
        assert th.equal(models[1].log_ent_coef, models[0].log_ent_coef)


def test_a_slim_checkpoint_of_other_settings_or_not_a_slim_checkpoint_is_refused(tmp_path):
    run, folder = interrupted_run(tmp_path, after=200)  # in stage 2: a resume loads its weights
    shutil.rmtree(folder / "checkpoint")
    slim = folder / SLIM_FILE
    changed = study(methods={"dair": {"algo": "dair", "embed_dim": 16}}).runs()[0]
    with pytest.raises(
        ValueError, match=re.escape(f"{run.key}: {slim} was made with other settings (changed: method)")
    ):
        execute_run(changed, tmp_path, verbose=0)
    tables = write_report(changed.study, tmp_path)["tables"].read_text()
    assert "dair seed 0: stale (its checkpoint was made with other settings)" in tables

    # Nothing in the file is run: a pickled object in place of the tensors is refused before it is built
    meta, _ = read_slim_file(slim)
    marker = tmp_path / "executed"
    with zipfile.ZipFile(slim, "w") as file:
        file.writestr("state.json", json.dumps(meta))
        tensors = io.BytesIO()
        th.save({"policy": Executes(marker)}, tensors)
        file.writestr("tensors.pt", tensors.getvalue())
    with pytest.raises(ValueError, match=re.escape(f"{slim}: cannot load it into the model of the study settings")):
        execute_run(run, tmp_path, verbose=0)
    assert not marker.exists()
    slim.write_text("{}")
    with pytest.raises(ValueError, match=re.escape(f"{slim} is not a slim checkpoint (a zip archive with state.json)")):
        execute_run(run, tmp_path, verbose=0)


class Executes:
    """An object whose unpickling would create ``marker``."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return Path.touch, (self.marker,)


def without_schedule(training):
    return {key: value for key, value in training.items() if key not in SCHEDULE_FIELDS}


def test_a_task_sets_its_update_schedule_curve_and_checkpoint_steps_and_the_long_pilot_compares_two():
    pilot = load_study(STUDIES / "long_pilot.yaml")
    grid = load_study(STUDIES / "cpu_repro.yaml")
    fast, slow = pilot.runs()
    task = grid.tasks["rearrange_2disc"]
    for run in (fast, slow):  # the grid's task, settings and DAIR, seed 0; the 1:3 curriculum
        assert run.task.env() == task.env() and run.task.transfer_n_objects == task.transfer_n_objects
        assert (run.method.settings, run.study.input_scale, run.seed) == (grid.methods["dair"].settings, 10.0, 0)
        assert [stage.n_objects for stage in run.task.curriculum] == [1, 2]
        assert 4 * run.task.curriculum[0].steps == run.task.budget
        assert without_schedule(run.training) == without_schedule(grid.training)

    def updates_per_sample(run):
        return run.training["gradient_steps"] / (run.training["n_envs"] * run.training["train_freq"])

    assert (updates_per_sample(fast), updates_per_sample(slow)) == (0.5, 0.125)
    assert (fast.training["buffer_size"], slow.training["buffer_size"]) == (200_000, 1_000_000)
    for run in (fast, slow):  # 150k updates, a curve point (50 episodes) and a checkpoint every 25k
        rate = updates_per_sample(run)
        assert run.task.budget * rate == 150_000 and run.evaluation["curve_episodes"] == 50
        assert run.evaluation["curve_every"] * rate == run.checkpoint_every * rate == 25_000
        assert run.settings()["training"] == run.training and run.settings()["evaluation"] == run.evaluation
    assert fast.training == grid.training and fast.settings()["training"] == grid.runs()[0].settings()["training"]

    rearrange = STUDY["tasks"]["rearrange"]
    with pytest.raises(StudyError, match=re.escape("tasks.rearrange.training: unknown key 'learning_rate' (allowed: "
                                                   "['buffer_size', 'gradient_steps', 'train_freq'])")):  # fmt: skip
        study(tasks={"rearrange": {**rearrange, "training": {"learning_rate": 1e-4}}})
    scheduled = {"rearrange": {**rearrange, "training": {"gradient_steps": 2}, "curve_every": 0}}
    with pytest.raises(StudyError) as error:
        study(tasks=scheduled, methods={"dair": {"algo": "dair", "training": {"gradient_steps": 4}}})
    assert "tasks.rearrange.training.gradient_steps: method 'dair' sets it too" in str(error.value)
    assert "tasks.rearrange.curve_every: must be an int >= 1, got 0" in str(error.value)


def killed(*args):
    """A call that a kill interrupts."""
    raise KeyboardInterrupt


def test_a_run_that_had_finished_training_is_evaluated_from_its_slim_checkpoint(tmp_path, monkeypatch):
    import sb3_dair.study.run as run_module

    run = study().runs()[0]
    folder = run.directory(tmp_path)
    with monkeypatch.context() as patch:  # the session ends during the final evaluation
        patch.setattr(run_module, "_finish", killed)
        with pytest.raises(KeyboardInterrupt):
            execute_run(run, tmp_path, verbose=0)
    meta, slim = read_slim_file(folder / SLIM_FILE)
    assert meta["state"]["stage_complete"] and meta["num_timesteps"] == 300
    shutil.rmtree(folder / "checkpoint")
    result = execute_run(run, tmp_path, verbose=0)
    assert result["num_timesteps"] == 300 and [point["num_timesteps"] for point in result["curve"]] == [100, 200, 300]
    (warm,) = result["warm_resumes"]
    assert (warm["step"], warm["refill_steps"]) == (300, 0) and "training had finished" in warm["reason"]
    _, params, _ = load_from_zip_file(folder / "model.zip", load_data=False)  # slim: the actor's weights
    assert params["policy"] and all(th.equal(value, slim["policy"][key]) for key, value in params["policy"].items())


def test_keep_checkpoints_leaves_a_finished_run_continuable(tmp_path):
    one_disc = {"config": "point_rearrange", "n_objects": 1, "budget": 200, "transfer_n_objects": []}
    run = study(keep_checkpoints=True, tasks={"rearrange": one_disc}).runs()[0]
    result = execute_run(run, tmp_path, verbose=0)
    folder = run.directory(tmp_path)
    assert result["num_timesteps"] == 200
    assert (folder / SLIM_FILE).is_file() and (folder / "checkpoint" / "checkpoint.json").is_file()
    assert parse_study(copy.deepcopy(STUDY)).keep_checkpoints is False  # the default removes them


def test_a_run_continues_another_studys_finished_run_with_a_longer_budget(tmp_path):
    # The pilot's winner going on in the long grid: same task, method, training and seed, a longer last stage.
    one_disc = {"config": "point_rearrange", "n_objects": 1, "budget": 200, "transfer_n_objects": []}
    short = study(keep_checkpoints=True, tasks={"rearrange": one_disc}).runs()[0]
    execute_run(short, tmp_path / "pilot", verbose=0)
    source = short.directory(tmp_path / "pilot")
    longer = study(tasks={"rearrange": {**one_disc, "budget": 300}},
                   continues={"rearrange/dair/seed0": str(source)}).runs()[0]  # fmt: skip
    result = execute_run(longer, tmp_path / "long", verbose=0)
    assert result["num_timesteps"] == 300
    assert result["continued_from"]["num_timesteps"] == 200
    assert result["continued_from"]["run_settings"]["task"]["budget"] == 200
    assert result["resumes"][-1]["num_timesteps"] == 200  # exactly, from the copied checkpoint and its buffer
    assert result["warm_resumes"] == []
    assert (source / "result.json").is_file()  # the source keeps its files
    # A finished continued run is finished under its own settings only: a longer budget now is refused, not skipped.
    longest = study(tasks={"rearrange": {**one_disc, "budget": 400}},
                    continues={"rearrange/dair/seed0": str(source)}).runs()[0]  # fmt: skip
    with pytest.raises(ValueError, match=r"result\.json was made with other settings"):
        execute_run(longest, tmp_path / "long", verbose=0)

    other_training = study(training={**STUDY["training"], "batch_size": 16},
                           tasks={"rearrange": {**one_disc, "budget": 300}},
                           continues={"rearrange/dair/seed0": str(source)}).runs()[0]  # fmt: skip
    with pytest.raises(ValueError, match=r"changed: training\)"):
        execute_run(other_training, tmp_path / "other", verbose=0)
    with pytest.raises(StudyError, match=r"continues\.rearrange/dair/seed7: not a run of this study"):
        study(continues={"rearrange/dair/seed7": str(source)})


def test_the_long_grids_extend_the_pilots_chosen_run_to_500k_updates_with_their_tests_planned():
    pilot = load_study(STUDIES / "long_pilot.yaml")
    chosen = next(run for run in pilot.runs() if run.task.name == "rearrange_2disc_ups0.125")
    rearrange, door = load_study(STUDIES / "long_rearrange.yaml"), load_study(STUDIES / "long_door.yaml")
    grid = load_study(STUDIES / "cpu_repro.yaml")
    for study, task in ((rearrange, "rearrange_2disc"), (door, "push_door")):
        assert study.seeds == (0, 1, 2) and set(study.methods) == {"dair", "attention"}
        assert study.methods["dair"].settings == grid.methods["dair"].settings
        assert study.methods["attention"].settings == grid.methods["attention"].settings
        for run in study.runs():  # the pilot's schedule, 500k updates, a curve point every 50k on 50 episodes
            assert run.training == chosen.training
            rate = run.training["gradient_steps"] / (run.training["n_envs"] * run.training["train_freq"])
            assert run.task.budget * rate == 500_000 and run.evaluation["curve_every"] * rate == 50_000
            assert run.evaluation["episodes"] == 200 and run.evaluation["curve_episodes"] == 50
            assert run.evaluation["seed"] == grid.evaluation["seed"] and run.study.input_scale == 10.0
        tests = {(test.metric, test.greater, test.than, test.task, test.seeds) for test in study.planned_tests}
        assert tests == {("success_rate", "dair", "attention", task, (0, 1, 2)),
                         ("domination_rate", "attention", "dair", task, (0, 1, 2))}  # fmt: skip
    grid_door_id, grid_door_kwargs = grid.tasks["push_door"].env()  # the grid's door task with the sparse reward
    assert door.tasks["push_door"].env() == (grid_door_id, {**grid_door_kwargs, "reward_type": "sparse"})
    assert door.continues == {}
    # Rearrange: the pilot's task and 1-disc stage, a longer 2-disc stage; DAIR seed 0 is the pilot's run going on
    (source,) = rearrange.continues.values()
    assert rearrange.continues == {"rearrange_2disc/dair/seed0": str(chosen.directory(pilot.output_dir))}
    dair0 = next(run for run in rearrange.runs() if run.key == "rearrange_2disc/dair/seed0")
    assert dair0.continues_from == Path(source)
    assert extension_problems(chosen.settings(), dair0.settings()) == []
    assert rearrange.tasks["rearrange_2disc"].curriculum[0] == chosen.task.curriculum[0]


def test_relative_continues_folders_are_read_against_the_project_of_the_output_folder(tmp_path):
    # A study run from a git worktree into a checkout's results must continue the checkout's runs, not the
    # worktree's committed, older copies of them.
    source = "results/pilot/runs/rearrange/dair/seed0"
    grid = study(output_dir="results/long", continues={"rearrange/dair/seed0": source})
    resolved = with_continues_resolved(grid, tmp_path / "checkout" / "results" / "long")
    assert resolved.continues == {"rearrange/dair/seed0": str(tmp_path / "checkout" / source)}
    assert resolved.runs()[0].continues_from == tmp_path / "checkout" / source
    assert with_continues_resolved(grid, None).continues == grid.continues  # the study's output_dir: as written
    assert with_continues_resolved(grid, "results/long").continues == grid.continues
    absolute = study(output_dir="results/long", continues={"rearrange/dair/seed0": str(tmp_path / "pilot")})
    assert with_continues_resolved(absolute, tmp_path / "anywhere").continues == absolute.continues
    with pytest.raises(StudyError, match=r"continues\.rearrange/dair/seed0: .* does not end in it"):
        with_continues_resolved(grid, tmp_path / "anywhere")


def test_a_run_refuses_to_continue_a_source_whose_checkpoints_are_older_than_its_result(tmp_path):
    one_disc = {"config": "point_rearrange", "n_objects": 1, "budget": 200, "transfer_n_objects": []}
    short = study(keep_checkpoints=True, tasks={"rearrange": one_disc}).runs()[0]
    with pytest.raises(KeyboardInterrupt):
        execute_run(short, tmp_path / "early", callbacks=[Stop(100)], verbose=0)
    execute_run(short, tmp_path / "pilot", verbose=0)
    source = short.directory(tmp_path / "pilot")
    for name in ("checkpoint", SLIM_FILE):  # the finished run's result beside the checkpoints of 100 steps
        target = source / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
        copy = shutil.copytree if name == "checkpoint" else shutil.copy2
        copy(short.directory(tmp_path / "early") / name, target)
    longer = study(tasks={"rearrange": {**one_disc, "budget": 300}},
                   continues={"rearrange/dair/seed0": str(source)}).runs()[0]  # fmt: skip
    with pytest.raises(ValueError, match=r"finished at 200 env steps but whose newest checkpoint is at 100"):
        execute_run(longer, tmp_path / "long", verbose=0)
