"""One run of a study (task x method x seed): train through its stages with periodic evaluations and checkpoints,
resume where an interrupted call stopped, then evaluate and write the run's files.

Files of a run (``<output_dir>/runs/<task>/<method>/seed<k>/``)::

    result.json        written last: final metrics, transfer metrics, learning curve, settings (the run is finished)
    failed.json        the error of the last failed attempt (removed once the run finishes)
    curve.csv          periodic deterministic evaluations on the target task (env steps, stage, criteria, goals
                       reached; result.json's curve also has goals reached by region)
    metrics.csv        final evaluation on the target task and the transfer evaluations (one row per object count,
                       criteria and goals reached)
    model.zip          the final model, slim (policy-only, ~0.24 MB for DAIR; :mod:`sb3_dair.tools.slim_model`):
                       ``python -m sb3_dair evaluate model.zip ...``, heatmaps, videos, transfer; not trainable
    stage<k>.zip       the model at the end of curriculum stage k (methods with a curriculum), slim as well
    checkpoint/        the resumable checkpoint of an unfinished run (model, replay buffer, state), see
                       :mod:`sb3_dair.study.checkpoint`; deleted when the run finishes (kept with
                       ``keep_checkpoints: true``); never committed
    resume.ckpt        the slim checkpoint of an unfinished run (no replay buffer, ~1.2 MB), written with every
                       checkpoint, see :mod:`sb3_dair.study.slim_checkpoint`; committed with the results, so that a
                       new machine resumes the run warm; deleted when the run finishes (kept
                       with ``keep_checkpoints: true``)

A run resumes from ``checkpoint/`` when it is there (the same machine: exactly, replay buffer included), else from
``resume.ckpt`` (a new machine): a *warm resume*. The model is built from the study settings and gets the slim
checkpoint's weights, optimiser states, temperatures, counters and random generators; its replay buffer starts
empty and is refilled by the current policy for ``learning_starts`` env steps without gradient updates (those steps
are env samples like any other: they count in ``num_timesteps`` and the budget), then training goes on.
``result.json`` lists every warm resume in ``warm_resumes``.

The runner reads none of its slim model files back: a stage starts from the previous stage's model in memory, or,
when a call resumes at the end of a stage, from the checkpoint written then (``checkpoint/``, else ``resume.ckpt``);
the transfer evaluations load the slim ``model.zip``, as a user would.
"""

from __future__ import annotations

import csv
import json
import math
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from bimanual_gym.metrics import CRITERIA
from sb3_dair.common.demonstrations import add_scripted_demonstrations
from sb3_dair.common.provenance import system_info
from sb3_dair.evaluation import evaluate_bimanual, load_model
from sb3_dair.study.checkpoint import (
    FAILED_FILE,
    RESULT_FILE,
    atomic_write_json,
    atomic_write_text,
    load_checkpoint,
    read_checkpoint,
    remove_checkpoints,
    save_checkpoint,
)
from sb3_dair.study.continuation import (
    CHECKPOINT_FOLDER,
    CONTINUED_FILE,
    extension_problems,
    record_continuation,
    take_over,
)
from sb3_dair.study.methods import ALGORITHM_CLASSES, build_model, demonstrations_misfit
from sb3_dair.study.schema import RunSpec
from sb3_dair.study.slim_checkpoint import SLIM_FILE, load_slim_checkpoint, read_slim_state, save_slim_checkpoint
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.slim_model import save_model

CURVE_COLUMNS = (
    "num_timesteps", "stage", "stage_n_objects", *CRITERIA, "goals_reached", "untouched_episodes", "episodes",
    "train_seconds",
)  # fmt: skip

#: the summary keys a learning-curve point keeps (goals reached tells a policy stuck on a helper region, such as a
#: door held open, from one that does nothing)
CURVE_SUMMARY_KEYS = (*CRITERIA, "goals_reached", "goals_reached_by_region", "untouched_episodes", "episodes")


def clean(summary: dict[str, Any]) -> dict[str, Any]:
    """JSON-safe summary: NaN (a criterion no episode defines) becomes ``None``."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in summary.items()}


class AnyObjectCountPredictor:
    """``predict`` of an attention policy on observations of any object count (the DAIR networks do not depend on
    it), for the learning curve of a curriculum stage on the target task. SB3's ``predict`` would refuse the
    observations, whose shapes differ from the model's observation space."""

    def __init__(self, model: BaseAlgorithm) -> None:
        self.policy = model.policy

    def predict(self, observation: dict[str, np.ndarray], deterministic: bool = True) -> tuple[np.ndarray, None]:
        self.policy.set_training_mode(False)
        obs = {key: th.as_tensor(value, device=self.policy.device).unsqueeze(0) for key, value in observation.items()}
        with th.no_grad():
            action = self.policy._predict(obs, deterministic=deterministic)  # type: ignore[arg-type]
        return self.policy.unscale_action(action.cpu().numpy())[0], None


class StudyCallback(BaseCallback):
    """Periodic deterministic evaluations on the target task, progress lines and checkpoints during ``learn``.

    One callback serves every ``learn`` call of a stage (a warm resume's refill, then training): the next evaluation
    and checkpoint are due at the same steps across them.

    :param run: the run
    :param state: the run state (learning curve, stage, resumes, train time), updated in place and checkpointed
    :param eval_env: the target task's env
    :param folder: the run's folder, where both checkpoints go (:func:`save_checkpoints`)
    :param verbose: print a progress line after every evaluation
    """

    def __init__(self, run: RunSpec, state: dict[str, Any], eval_env: gym.Env, folder: Path, verbose: int = 1) -> None:
        super().__init__(verbose)
        self.run, self.state, self.eval_env, self.folder = run, state, eval_env, folder
        self.evaluation = run.evaluation
        self.started = time.time()
        self.train_seconds_before = float(state.get("train_seconds", 0.0))
        self.next_eval: int | None = None
        self.next_checkpoint = 0
        #: off while a warm resume refills the replay buffer: its checkpoint would record gradient_steps = 0
        self.checkpoints = True

    def _on_training_start(self) -> None:
        steps = self.model.num_timesteps
        if self.next_eval is None:  # the stage's first learn call
            self.next_eval = _next_multiple(steps, self.evaluation["curve_every"])
            self.next_checkpoint = _next_multiple(steps, self.run.checkpoint_every)
        self.started = time.time()
        self.train_seconds_before = float(self.state.get("train_seconds", 0.0))

    def _on_training_end(self) -> None:
        self.state["train_seconds"] = self.train_seconds()  # where the stage's next learn call goes on

    def train_seconds(self) -> float:
        return self.train_seconds_before + time.time() - self.started

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        # Here, not in _on_step: SB3 calls _on_step before it stores the step's transitions, so a checkpoint written
        # there would count one vectorised step more than its replay buffer holds.
        steps = self.model.num_timesteps
        assert self.next_eval is not None
        if steps >= self.next_eval:
            self.next_eval = _next_multiple(steps, self.evaluation["curve_every"])
            self.evaluate()
        if self.checkpoints and steps >= self.next_checkpoint:
            self.next_checkpoint = _next_multiple(steps, self.run.checkpoint_every)
            self.checkpoint()

    def evaluate(self) -> dict[str, Any]:
        model = self.model
        same_space = model.observation_space == self.eval_env.observation_space
        predictor = model if same_space else AnyObjectCountPredictor(model)
        summary = evaluate_bimanual(
            predictor,  # type: ignore[arg-type]
            self.eval_env,
            n_episodes=self.evaluation["curve_episodes"],
            seed=self.evaluation["seed"],
            deterministic=self.evaluation["deterministic"],
        )
        stage = self.state["stage"]
        row = {
            "num_timesteps": int(model.num_timesteps),
            "stage": stage + 1,
            "stage_n_objects": self.run.task.stages_for(self.run.method)[stage].n_objects,
            **{key: clean(summary)[key] for key in CURVE_SUMMARY_KEYS},
            "train_seconds": round(self.train_seconds(), 1),
        }
        self.state["curve"].append(row)
        if self.verbose:
            print(progress_line(self.run, row), flush=True)
        return row

    def checkpoint(self) -> None:
        self.state["train_seconds"] = self.train_seconds()
        save_checkpoints(self.model, self.folder, self.state)


def save_checkpoints(model: BaseAlgorithm, folder: Path, state: dict[str, Any]) -> None:
    """Both checkpoints of a run in its ``folder``: the full one (replay buffer included) for this machine and the
    slim one that is committed for another."""
    save_checkpoint(model, folder / CHECKPOINT_FOLDER, state)
    save_slim_checkpoint(model, folder / SLIM_FILE, state)


def _next_multiple(steps: int, every: int) -> int:
    """The first multiple of ``every`` after ``steps``."""
    return (steps // every + 1) * every


def progress_line(run: RunSpec, row: dict[str, Any]) -> str:
    def fmt(value: Any) -> str:
        return "-" if value is None else f"{value:.2f}"

    n_stages = len(run.task.stages_for(run.method))
    stage = f", stage {row['stage']}/{n_stages}" if n_stages > 1 else ""
    return (
        f"[{run.key}] {row['num_timesteps']}/{run.task.budget} steps{stage}: success {fmt(row['success_rate'])}, "
        f"domination {fmt(row['domination_rate'])}, conflict {fmt(row['conflict_rate'])}, "
        f"{row['train_seconds'] / 60:.1f} min"
    )


def _make_env(run: RunSpec, n_objects: int | None, n_envs: int, seed: int) -> Any:
    env_id, kwargs = run.task.env(n_objects)
    return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=kwargs)


def _write_csv(path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> None:
    from io import StringIO

    buffer = StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buffer.getvalue())


def _comparable(settings: dict[str, Any]) -> Any:
    """``settings`` as they read back from JSON (tuples become lists)."""
    return json.loads(json.dumps(settings))


def settings_accepted(run: RunSpec, recorded: dict[str, Any] | None, extensible: bool = True) -> bool:
    """Whether a checkpoint (``extensible``) or a result of ``recorded`` settings belongs to the run: they are the
    run's settings, or, for a checkpoint of a run that continues another study's run (``continues``), settings that
    the current ones extend. A result is finished under its own settings only."""
    current = _comparable(run.settings())
    extends = extensible and recorded is not None and run.continues_from is not None
    if extends and not extension_problems(recorded, current):  # type: ignore[arg-type]
        return True
    return recorded == current


def check_settings(run: RunSpec, recorded: dict[str, Any] | None, source: Path, extensible: bool = True) -> None:
    """``ValueError`` unless ``recorded`` (read from ``source``, a checkpoint or, not ``extensible``, a result) are
    accepted for the run (:func:`settings_accepted`)."""
    current = _comparable(run.settings())
    if not settings_accepted(run, recorded, extensible):
        changed = sorted(key for key in current if (recorded or {}).get(key) != current[key])
        if extensible and recorded is not None and run.continues_from is not None:  # beyond extending the run
            changed = extension_problems(recorded, current)
        raise ValueError(
            f"{run.key}: {source} was made with other settings (changed: {', '.join(changed)}); restore the study "
            "file, or delete it to start the run anew"
        )


def is_finished(run: RunSpec, output_dir: str | Path) -> bool:
    """Whether the run has a ``result.json`` of its current settings."""
    path = run.directory(output_dir) / RESULT_FILE
    if not path.is_file():
        return False
    result = json.loads(path.read_text())
    return result.get("status") == "finished" and result.get("run_settings") == _comparable(run.settings())


def checkpoint_progress(run: RunSpec, output_dir: str | Path) -> dict[str, Any] | None:
    """How far an interrupted run got, from its checkpoint (else its slim checkpoint, ``"checkpoint": "slim"``: it
    would resume warm): ``status`` ``"unfinished"`` with ``num_timesteps``, ``train_seconds``, the learning
    ``curve`` so far and its ``warm_resumes``; ``"stale"`` for a checkpoint of other settings (the run would refuse
    it); ``None`` without a checkpoint. An unreadable checkpoint is ``"unfinished"`` with the ``error`` that
    resuming it would raise."""
    folder = run.directory(output_dir)
    try:
        state, kind = read_checkpoint(folder / CHECKPOINT_FOLDER), "full"
        if state is None:
            state, kind = read_slim_state(folder / SLIM_FILE), "slim"
    except (OSError, ValueError) as error:  # a checkpoint directory, JSON or archive gone missing or broken
        return {"status": "unfinished", "error": f"checkpoint unreadable: {error}"}
    if state is None:
        return None
    if not settings_accepted(run, state.get("run_settings")):
        return {"status": "stale", "error": "its checkpoint was made with other settings"}
    progress = {key: state[key] for key in ("num_timesteps", "train_seconds", "curve")}
    return {"status": "unfinished", **progress, "warm_resumes": state.get("warm_resumes", []),
            **({"checkpoint": "slim"} if kind == "slim" else {})}  # fmt: skip


def execute_run(
    run: RunSpec, output_dir: str | Path, callbacks: Sequence[BaseCallback] = (), verbose: int = 1
) -> dict[str, Any]:
    """Train, evaluate and record one run, resuming from its checkpoint; a finished run is returned as it is.

    :param run: the run
    :param output_dir: the study's output folder
    :param callbacks: more SB3 callbacks for every ``learn`` call
    :param verbose: print progress lines
    :return: the run's ``result.json`` content
    """
    folder = run.directory(output_dir)
    result_path = folder / RESULT_FILE
    if result_path.is_file():
        result = json.loads(result_path.read_text())
        check_settings(run, result.get("run_settings"), result_path, extensible=False)
        if verbose:
            print(f"[{run.key}] finished before, skipped", flush=True)
        return result
    folder.mkdir(parents=True, exist_ok=True)
    study, task, method = run.study, run.task, run.method
    th.set_num_threads(study.resources["torch_threads"])
    training = run.training
    device = study.resources["device"]
    algorithm = ALGORITHM_CLASSES[method.algo]
    stages = task.stages_for(method)
    stage_ends = np.cumsum([stage.steps for stage in stages]).tolist()
    checkpoint_folder = folder / CHECKPOINT_FOLDER
    eval_env_id, eval_kwargs = task.env()
    eval_env = gym.make(eval_env_id, **eval_kwargs)

    if run.continues_from is not None and not (folder / CONTINUED_FILE).is_file():
        take_over(run, folder, verbose)
    # This machine's checkpoint (replay buffer included) if there is one, else the committed slim one (a new machine)
    full = read_checkpoint(checkpoint_folder)
    slim_path = folder / SLIM_FILE
    saved = full if full is not None else read_slim_state(slim_path)
    warm = full is None and saved is not None
    if saved is not None:
        check_settings(run, saved.get("run_settings"), slim_path if warm else checkpoint_folder)
    if verbose:
        source = SLIM_FILE if warm else "checkpoint"
        where = "from scratch" if saved is None else f"from its {source} at {saved['num_timesteps']} steps"
        print(f"[{run.key}] starting {where}: {len(stages)} stage(s), {task.budget} env steps", flush=True)
    state: dict[str, Any] = {"stage": 0, "stage_complete": False, "curve": [], "resumes": [], "warm_resumes": [],
                             "train_seconds": 0.0, "run_settings": _comparable(run.settings())}  # fmt: skip
    if task.demonstrations:  # absent otherwise, as in the runs recorded before demonstrations existed
        state["demonstrations"] = []
    if saved is not None:  # checkpoints written before warm resumes existed have no warm_resumes
        state = {key: saved.get(key, value) for key, value in state.items()}
        if (folder / CONTINUED_FILE).is_file():
            record_continuation(folder, state)
            state["run_settings"] = _comparable(run.settings())  # the run's from now on
        if state["stage_complete"] and saved["num_timesteps"] < stage_ends[state["stage"]]:
            state["stage_complete"] = False  # a continued run's last stage is longer now: it goes on
    model: BaseAlgorithm | None = None
    refill = 0
    first = state["stage"] + (1 if state["stage_complete"] else 0)
    if saved is not None and state["stage_complete"]:
        # The model at the end of its last stage, from its checkpoint: the final model, or the next stage's start
        env = _make_env(run, stages[state["stage"]].n_objects, 1, run.seed)
        if warm:
            model, _ = _warm_resume(run, env, slim_path, state, verbose)
        else:
            model, _ = load_checkpoint(algorithm, checkpoint_folder, env, device=device)
            _set_compile(model, study.resources["compile"])
    for index in range(first, len(stages)):
        stage = stages[index]
        env = _make_env(run, stage.n_objects, training["n_envs"], run.seed + 1000 * index)
        resumed = saved is not None and index == state["stage"] and not state["stage_complete"]
        if resumed and warm:
            model, refill = _warm_resume(run, env, slim_path, state, verbose)
        elif resumed:
            model, _ = load_checkpoint(algorithm, checkpoint_folder, env, device=device)
            _set_compile(model, study.resources["compile"])
            buffer_size = model.replay_buffer.size() if isinstance(model, OffPolicyAlgorithm) else 0  # type: ignore[union-attr]
            state["resumes"].append({"num_timesteps": int(model.num_timesteps), "replay_buffer_size": int(buffer_size)})
            if verbose:
                n_envs = training["n_envs"]
                print(f"[{run.key}] resumed at {model.num_timesteps} steps, {buffer_size * n_envs} transitions "
                      f"buffered ({buffer_size} per env)", flush=True)  # fmt: skip
        elif index == 0:
            model = build_model(method, training, study.input_scale, env, run.seed, device=device,
                                compile=study.resources["compile"])  # fmt: skip
        else:
            from sb3_dair.dair.transfer import transfer

            # Weights, optimiser states and temperatures carry over (the previous stage's model, in memory: the stage
            # zips are slim); the replay buffer restarts empty, so wait for learning_starts new samples before updating.
            assert model is not None, "a stage after the first starts from the previous stage's model"
            model = transfer(ModelFile.of_model(model, folder / f"stage{index}.zip"), env, device=device)
            _set_compile(model, study.resources["compile"])
            model.learning_starts = model.num_timesteps + training["learning_starts"]  # type: ignore[attr-defined]
            model.set_random_seed(run.seed + 1000 * index)
        state.update(stage=index, stage_complete=False)
        if task.demonstrations and not (saved is not None and index == saved["stage"]):
            _add_demonstrations(run, model, stage_ends[index], state, verbose)  # type: ignore[arg-type]
        callback = StudyCallback(run, state, eval_env, folder, verbose)
        if resumed and refill > 0:
            _refill(model, min(refill, stage_ends[index] - model.num_timesteps), callback, callbacks)  # type: ignore[arg-type]
        remaining = int(stage_ends[index] - model.num_timesteps)
        if remaining > 0:
            model.learn(remaining, callback=[callback, *callbacks], reset_num_timesteps=False)
        state.update(stage_complete=True, train_seconds=callback.train_seconds())
        if index + 1 < len(stages):  # a record of the stage (the next one starts from the model in memory)
            save_model(model, folder / f"stage{index + 1}.zip", slim=True)
        save_checkpoints(model, folder, state)
        env.close()
    assert model is not None
    return _finish(run, folder, model, state, eval_env, verbose)


def _set_compile(model: BaseAlgorithm, compile: bool | str) -> None:
    """The study's ``resources.compile`` for a model loaded from a file (which carries the value it was saved with)."""
    if hasattr(model, "compiled_step"):  # sb3_dair.SAC: DAIR, Attention, per-agent SAC+MLP
        model.compile = compile  # type: ignore[attr-defined]


def _warm_resume(run: RunSpec, env: Any, path: Path, state: dict[str, Any], verbose: int) -> tuple[BaseAlgorithm, int]:
    """The run's model built from the study settings on ``env`` and loaded from its slim checkpoint at ``path`` (no
    local checkpoint: a new machine), the warm resume recorded in ``state``; returns the model and the env steps
    its empty replay buffer is to be refilled with before updates go on (``learning_starts``; 0 when its stage had
    finished: the final model, or the model the next stage starts from)."""
    training = run.training
    device = run.study.resources["device"]
    model = build_model(run.method, training, run.study.input_scale, env, run.seed, device=device,
                        compile=run.study.resources["compile"])  # fmt: skip
    load_slim_checkpoint(model, path)
    steps = int(model.num_timesteps)
    refill = 0 if state["stage_complete"] else training["learning_starts"]
    if refill:
        reason = (f"no local checkpoint (new machine): resumed from {SLIM_FILE}, replay buffer refilled by the policy "
                  f"for {refill} env steps (counted in the budget) before gradient updates went on")  # fmt: skip
        if steps < model.learning_starts:  # type: ignore[attr-defined]
            reason += f"; random actions until step {model.learning_starts}, the stage's warm-up, as planned"  # type: ignore[attr-defined]
        if run.task.demonstrations:  # they count in the budget once
            reason += "; the stage's scripted demonstrations, lost with the replay buffer, are not repeated"
    elif state["stage"] + 1 < len(run.task.stages_for(run.method)):
        reason = (f"no local checkpoint (new machine): stage {state['stage'] + 1} had finished; the next stage starts "
                  f"from {SLIM_FILE}'s model (target networks rebuilt, optimiser moments from bfloat16)")  # fmt: skip
    else:
        reason = f"no local checkpoint (new machine): training had finished; the final model is {SLIM_FILE}'s"
    record = {"step": steps, "n_updates": int(model._n_updates), "refill_steps": refill, "reason": reason}
    state["warm_resumes"].append(record)
    if verbose:
        print(f"[{run.key}] warm resume at {steps} steps: {reason}", flush=True)
    return model, refill


def _refill(model: OffPolicyAlgorithm, steps: int, callback: StudyCallback, callbacks: Sequence[BaseCallback]) -> None:
    """``steps`` env steps of the current policy into the replay buffer, without gradient updates (a warm resume).

    SB3 acts with the policy from ``learning_starts`` on (the rebuilt model has the stage's, which the run has passed
    unless it stopped in the stage's random warm-up) and makes ``gradient_steps`` updates per rollout after it: with
    ``gradient_steps`` set to 0 for the refill, it collects with the policy and updates nothing. No checkpoint is
    written meanwhile (it would keep ``gradient_steps = 0``); the evaluations due go on.
    """
    if steps <= 0:
        return
    gradient_steps = model.gradient_steps
    model.gradient_steps, callback.checkpoints = 0, False
    try:
        model.learn(steps, callback=[callback, *callbacks], reset_num_timesteps=False)
    finally:
        model.gradient_steps, callback.checkpoints = gradient_steps, True


def _add_demonstrations(
    run: RunSpec, model: OffPolicyAlgorithm, stage_end: int, state: dict[str, Any], verbose: int
) -> None:
    """The task's scripted demonstrations into a stage's fresh replay buffer; their time counts as training."""
    episode_steps = model.get_env().envs[0].spec.max_episode_steps  # type: ignore[union-attr]
    misfit = demonstrations_misfit(run.task, stage_end - model.num_timesteps, episode_steps)
    if misfit is not None:  # check_study refuses it before a grid starts; this guards a run started on its own
        raise ValueError(misfit)
    started = time.time()
    added = add_scripted_demonstrations(model, run.task.demonstrations)
    state["train_seconds"] = float(state["train_seconds"]) + time.time() - started
    state["demonstrations"].append({"stage": state["stage"] + 1, **added})
    if verbose:
        print(f"[{run.key}] {added['episodes']} scripted demonstrations ({added['env_steps']} env steps, "
              f"{added['successes']} successful) in the replay buffer", flush=True)  # fmt: skip


def _finish(
    run: RunSpec, folder: Path, model: BaseAlgorithm, state: dict[str, Any], eval_env: gym.Env, verbose: int
) -> dict[str, Any]:
    """Final and transfer evaluations, the run's files, and the removal of its checkpoint."""
    study, task, method = run.study, run.task, run.method
    evaluation = run.evaluation
    protocol = dict(
        n_episodes=evaluation["episodes"], seed=evaluation["seed"], deterministic=evaluation["deterministic"]
    )
    save_model(model, folder / "model.zip", slim=True)
    final = clean(evaluate_bimanual(model, eval_env, **protocol))
    rows = [{"kind": "final", "n_objects": task.n_objects, **final}]
    transfer: dict[str, Any] = {}
    for n_objects in task.transfer_n_objects:
        if not method.transferable:
            transfer[str(n_objects)] = None  # the MLP networks' input width depends on the object count
            continue
        env_id, kwargs = task.env(n_objects)
        env = gym.make(env_id, **kwargs)
        loaded, _, _ = load_model(folder / "model.zip", env, algo="dair", device=study.resources["device"])
        transfer[str(n_objects)] = clean(evaluate_bimanual(loaded, env, **protocol))
        rows.append({"kind": "transfer", "n_objects": n_objects, **transfer[str(n_objects)]})
        env.close()
    env_id, env_kwargs = task.env()
    result = {
        "status": "finished",
        "run_settings": state["run_settings"],
        "study": study.name,
        "task": task.name,
        "method": method.name,
        "algo": method.algo,
        "seed": run.seed,
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "settings": method.settings,
        "training": run.training,
        "input_scale": study.input_scale,
        "budget": task.budget,
        "stages": [{"n_objects": s.n_objects, "steps": s.steps} for s in task.stages_for(method)],
        "num_timesteps": int(model.num_timesteps),
        "train_seconds": round(float(state["train_seconds"]), 1),
        "compile": study.resources["compile"],  # how the steps ran (SAC(compile=...)); absent in earlier runs
        "evaluation_protocol": evaluation,
        "final": final,
        "transfer": transfer,
        "curve": state["curve"],
        "resumes": state["resumes"],
        "warm_resumes": state["warm_resumes"],
        **({"demonstrations": state["demonstrations"]} if "demonstrations" in state else {}),
        **({"continued_from": state["continued_from"]} if "continued_from" in state else {}),
        "system": system_info(),  # of the machine that finished the run (resumes may have run elsewhere)
    }
    _write_csv(folder / "curve.csv", state["curve"], CURVE_COLUMNS)
    measured = (*CRITERIA, "goals_reached")
    metric_columns = ("kind", "n_objects", "episodes", *measured, *(f"{c}_std" for c in measured), "untouched_episodes")
    _write_csv(folder / "metrics.csv", rows, metric_columns)
    atomic_write_json(folder / RESULT_FILE, result)
    if verbose:
        print(f"[{run.key}] finished: success {final['success_rate']:.2f} ({final['episodes']} episodes)", flush=True)
    (folder / FAILED_FILE).unlink(missing_ok=True)
    if not study.keep_checkpoints:  # kept, a longer study can continue the run
        remove_checkpoints(folder / CHECKPOINT_FOLDER)
        (folder / SLIM_FILE).unlink(missing_ok=True)
    eval_env.close()
    return result


def execute_run_safely(run: RunSpec, output_dir: str | Path, verbose: int = 1) -> dict[str, Any]:
    """:func:`execute_run`, with a failure recorded in ``failed.json`` and returned (``status: failed``) instead
    of raised, so that one failed run neither stops the grid nor disappears from the tables."""
    try:
        return execute_run(run, output_dir, verbose=verbose)
    except Exception as error:  # every failure must reach the tables
        failure = {
            "status": "failed",
            "task": run.task.name,
            "method": run.method.name,
            "seed": run.seed,
            "error": f"{type(error).__name__}: {error}",
            "traceback": traceback.format_exc(),
        }
        atomic_write_json(run.directory(output_dir) / FAILED_FILE, failure)
        print(f"[{run.key}] FAILED: {failure['error']}", flush=True)
        return failure
