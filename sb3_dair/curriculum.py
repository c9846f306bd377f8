"""Curriculum training over the number of objects (paper section 5.3, appendix Table 6), declared in a config file.

A curriculum file (``zoo_configs/curriculum.yml``) maps env IDs to stages; the algorithm's hyper-parameters come from
its zoo config (``--conf-file``). Stage ``k`` trains a model on the task with ``n_objects`` objects for
``n_timesteps`` samples (or until the rolling training success rate reaches ``success_threshold``), starting from
the weights of stage ``k - 1`` (:func:`sb3_dair.transfer`: the DAIR networks do not depend on the number of objects).

Outputs, one zoo run folder per stage so that ``python -m sb3_dair.zoo enjoy -f LOG --algo dair --env ENV --exp-id
k`` replays stage ``k``::

    LOG/ALGO/ENV_k/ENV.zip            the stage's final model
    LOG/ALGO/ENV_k/metrics.json       evaluation (success, domination, conflict, finish steps) and training summary
    LOG/ALGO/ENV_k/progress.csv       SB3 logger output (rollout/success_rate, rollout/domination_rate, ...)
    LOG/ALGO/ENV_k/rl_model_*_steps.zip  checkpoints (``--save-freq``) and the one written on interruption
    LOG/ALGO/ENV_k/ENV/config.yml     the zoo's record of the stage's hyper-parameters and arguments
    LOG/ALGO/curriculum.json          the stages and the ones completed

Running the same command again resumes: completed stages (with ``metrics.json``, or a final model whose evaluation
failed: only the evaluation is redone) are never retrained, and an interrupted stage continues from its newest
checkpoint that loads (torn ones are skipped and named) with the remaining budget, its replay buffer, counters and
logs: ``progress.csv`` and ``monitor.csv`` are continued (rows logged after the checkpoint are dropped, as those steps
are run again). Every file is written atomically (:mod:`sb3_dair.tools.files`), so a kill at any moment, even during
a checkpoint, loses at most the steps since the last checkpoint. Models and replay buffers are loaded without running
their pickles (:mod:`sb3_dair.tools.model_files`). The curriculum file, the zoo config entry and ``-params`` are all
checked before any work starts. ``normalize`` (VecNormalize) is refused: its statistics change shape with the number
of objects.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import re
import sys
import time
import zipfile
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from sb3_dair.evaluation import evaluate_bimanual, load_model
from sb3_dair.tools.args import parse_pairs
from sb3_dair.tools.config_files import load_entry, read_yaml
from sb3_dair.tools.curriculum_file import Curriculum, Stage, load_curriculum
from sb3_dair.tools.files import (
    atomic_write_text,
    remove_temporaries,
    resumable_logger,
    save_checkpoint,
    truncate_monitor,
    truncate_progress,
    truncate_rows,
)
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.options import add_threads_arg, set_threads
from sb3_dair.tools.run_files import load_replay_buffer
from sb3_dair.tools.slim_model import save_model
from sb3_dair.tools.task_record import remember_task
from sb3_dair.zoo.config import check_entry
from sb3_dair.zoo.experiment import ZooExperimentManager
from sb3_dair.zoo.registration import register_algos


class StopOnSuccess(BaseCallback):
    """Stops training once the mean training success over the last ``window`` episodes reaches ``threshold``."""

    def __init__(self, threshold: float, window: int = 100):
        super().__init__()
        self.threshold, self.window = threshold, window
        self.reached = False

    def _on_step(self) -> bool:
        successes = list(self.model.ep_success_buffer)[-self.window :]
        self.reached = len(successes) >= self.window and float(np.mean(successes)) >= self.threshold
        return not self.reached


_CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip$")


def checkpoints(folder: Path) -> list[tuple[Path, int]]:
    """The checkpoints ``rl_model_<steps>_steps.zip`` of ``folder`` and their step counts, newest first."""
    found = [
        (path, int(match.group(1)))
        for path in folder.glob("rl_model_*_steps.zip")
        if (match := _CHECKPOINT.search(path.name))
    ]
    return sorted(found, key=lambda item: item[1], reverse=True)


def checkpoint_problem(path: Path) -> str | None:
    """Why a checkpoint cannot be resumed from (a torn or unreadable zip, a missing weights file), or ``None``."""
    try:
        with zipfile.ZipFile(path) as archive:
            if (bad := archive.testzip()) is not None:
                return f"corrupt member {bad}"
            if "policy.pth" not in archive.namelist():
                return "no policy weights"
        ModelFile.open(path)  # a slim file passes: the zoo refuses to train it, naming it
    except (zipfile.BadZipFile, OSError, ValueError) as error:
        return str(error)
    return None


def latest_checkpoint(folder: Path) -> tuple[Path, int] | None:
    """The newest checkpoint of ``folder`` that loads (see :func:`checkpoint_problem`), naming the ones skipped (and
    the temporary files of writes that a kill interrupted, which are deleted)."""
    for stale in remove_temporaries(folder) if folder.is_dir() else []:
        print(f"[curriculum] removed {stale.name}: a write interrupted before it completed")
    for path, steps in checkpoints(folder):
        if (problem := checkpoint_problem(path)) is None:
            return path, steps
        print(f"[curriculum] skipping checkpoint {path.name}: {problem}")
    return None


def _stage_args(
    algo: str, env_id: str, conf_file: str, env_kwargs: dict, seed: int, **extra: Any
) -> argparse.Namespace:
    # The fields the zoo saves in args.yml and that its enjoy / record_video read back (env_kwargs).
    return argparse.Namespace(algo=algo, env=env_id, conf_file=conf_file, env_kwargs=env_kwargs, seed=seed, **extra)


def check_run(
    algo: str, env_id: str, conf_file: str, curriculum: Curriculum, hyperparams: dict[str, Any] | None
) -> dict[str, Any]:
    """Everything a run needs, checked before any work: the zoo config entry (its problems, see
    :func:`sb3_dair.zoo.config.check_entry`), the overrides, no ``normalize``; returns the entry's ``env_kwargs``."""
    content = read_yaml(conf_file)
    if env_id not in content:
        raise ValueError(f"{conf_file}: no entry for {env_id} (has: {sorted(content)})")
    entry = {**content[env_id], **(hyperparams or {})}
    if entry.get("normalize"):
        raise ValueError(
            f"{conf_file}: {env_id}: normalize (VecNormalize) is not supported by the curriculum: its statistics of "
            "the objects change shape with n_objects; remove it or train the stages one by one with the zoo"
        )
    env_kwargs = entry.get("env_kwargs") or {}
    for number, stage in enumerate(curriculum.stages, start=1):
        stage_entry = {**entry, "env_kwargs": {**env_kwargs, **stage.env_kwargs, "n_objects": stage.n_objects}}
        if problems := check_entry(algo, env_id, stage_entry):
            raise ValueError(f"{conf_file} with the overrides, stage {number}: " + "; ".join(problems))
    return dict(env_kwargs)


@dataclasses.dataclass
class _StageRun:
    """Where one stage of a run stands (see :func:`run_curriculum`)."""

    number: int
    stage: Stage
    env_id: str
    folder: Path
    env_kwargs: dict[str, Any]  # the entry's, then the stage's, then its n_objects
    start_from: str = ""
    done_steps: int = 0

    @property
    def remaining(self) -> int:
        return self.stage.n_timesteps - self.done_steps

    @property
    def model_path(self) -> Path:
        return self.folder / f"{self.env_id}.zip"

    @property
    def metrics_path(self) -> Path:
        return self.folder / "metrics.json"


def _cut_logs(run: _StageRun) -> None:
    """Keep the log rows an interrupted stage's checkpoint had: those logged later belong to steps that run again,
    so each is logged once. Done before the envs open their monitor files (they append to the files they open)."""
    if not run.done_steps:
        return
    record = run.folder / f"rl_model_logs_{run.done_steps}_steps.json"
    if record.is_file():  # the row counts at the checkpoint: exact
        for name, rows in json.loads(record.read_text()).items():
            if (run.folder / name).is_file():
                truncate_rows(run.folder / name, rows)
        return
    # a checkpoint written by another tool: cut by step counts
    truncate_progress(run.folder / "progress.csv", run.done_steps)
    n_envs = int(ModelFile.open(run.start_from).raw.get("n_envs", 1))
    for monitor in run.folder.glob("*.monitor.csv"):
        truncate_monitor(monitor, run.done_steps // n_envs)


def _refill_episode_statistics(run: _StageRun, model: BaseAlgorithm) -> None:
    """Give a resumed model the episode statistics (``rollout/ep_rew_mean``, ``rollout/success_rate``,
    :class:`StopOnSuccess`) of the episodes its monitor files keep, and keep the monitors' clock running."""
    monitors = sorted(run.folder.glob("*.monitor.csv"))
    if not run.done_steps or not monitors:
        return
    _continue_monitor_clocks(model)
    episodes = [row for monitor in monitors for row in _monitor_rows(monitor)]
    window = model._stats_window_size  # SB3 has no public accessor for the episode window
    model.ep_info_buffer = deque(
        ({key: float(row[key]) for key in ("r", "l", "t")} for row in episodes[-window:]), maxlen=window
    )
    successes = [float(row["is_success"]) for row in episodes if row.get("is_success") not in (None, "")]
    model.ep_success_buffer = deque(successes[-window:], maxlen=window)


def _monitor_rows(path: Path) -> list[dict[str, str]]:
    with open(path) as file:
        return list(csv.DictReader(line for line in file if not line.startswith("#")))


def _continue_monitor_clocks(model: BaseAlgorithm) -> None:
    # A Monitor continuing a file (override_existing=False) counts its times from its own start; the file's header has
    # the first run's start: resume from there so that "t" keeps growing (rl_zoo3 envs live in this process).
    for env in getattr(model.get_env(), "envs", []):
        while env is not None and not isinstance(env, Monitor):
            env = getattr(env, "env", None)
        if env is not None and env.results_writer is not None:
            with open(env.results_writer.file_handler.name) as file:
                env.t_start = json.loads(file.readline()[1:])["t_start"]


def _restore_replay_buffer(run: _StageRun, model: BaseAlgorithm, trust_model: bool) -> None:
    """Give a resumed stage the replay buffer saved with its checkpoint; without one, it collects
    ``learning_starts`` samples again before training."""
    if not run.done_steps:
        return
    buffer = run.folder / f"rl_model_replay_buffer_{run.done_steps}_steps.pkl"
    if buffer.is_file() and trust_model:
        model.load_replay_buffer(buffer)  # type: ignore[attr-defined]
    elif buffer.is_file():
        load_replay_buffer(model, buffer)
    else:
        print(f"[curriculum] no replay buffer beside the checkpoint ({buffer.name}): it restarts empty")
        model.learning_starts += model.num_timesteps  # type: ignore[attr-defined]


@dataclasses.dataclass(frozen=True)
class _CurriculumRun:
    """One call of :func:`run_curriculum` (its arguments are documented there), with one method per step of a stage:
    resume, set up, train, evaluate, record."""

    algo: str
    env_id: str
    conf_file: str
    curriculum: Curriculum
    log_folder: str | Path
    entry_env_kwargs: dict[str, Any]  # the zoo config entry's (see check_run)
    seed: int
    save_freq: int
    eval_freq: int
    device: str
    verbose: int
    progress_bar: bool
    hyperparams: dict[str, Any] | None
    on_stage_start: Callable[[int, BaseAlgorithm], None] | None
    callbacks: Sequence[BaseCallback]
    trust_model: bool

    @property
    def root(self) -> Path:
        return Path(self.log_folder) / self.algo

    def run(self) -> list[dict[str, Any]]:
        """Every stage in turn, each starting from the previous one's final model; the metrics of every stage."""
        self.root.mkdir(parents=True, exist_ok=True)
        results: list[dict[str, Any]] = []
        previous_model = ""
        for number, stage in enumerate(self.curriculum.stages, start=1):
            env_kwargs = {**self.entry_env_kwargs, **stage.env_kwargs, "n_objects": stage.n_objects}
            folder = self.root / f"{self.env_id}_{number}"
            run = _StageRun(number, stage, self.env_id, folder, env_kwargs, start_from=previous_model)
            finished = self._finished(run)
            results.append(finished if finished is not None else self._train_and_evaluate(run))
            previous_model = str(run.model_path)
            self._record(results)
        return results

    def _header(self, run: _StageRun) -> str:
        return f"[curriculum] stage {run.number}/{len(self.curriculum.stages)}: {run.stage.n_objects} object(s)"

    def _finished(self, run: _StageRun) -> dict[str, Any] | None:
        """Resume a finished stage: its recorded metrics, or those of its final model evaluated again when its
        evaluation did not complete; ``None`` when it still has to train (a finished stage is never retrained)."""
        if run.metrics_path.exists():
            print(f"{self._header(run)}: done before, skipped ({run.metrics_path})")
            return json.loads(run.metrics_path.read_text())
        if run.model_path.exists() and checkpoint_problem(run.model_path) is None:
            print(f"{self._header(run)}: trained before, evaluating {run.model_path}")
            return self._evaluate(run, None, {})
        return None

    def _train_and_evaluate(self, run: _StageRun) -> dict[str, Any]:
        self._resume(run)
        manager, model = self._set_up(run)
        stopped, seconds = self._train(run, manager, model)
        metrics = self._evaluate(run, model, {"stopped_at_threshold": stopped, "train_seconds": seconds})
        print(f"[curriculum] stage {run.number} done: success {metrics['evaluation']['success_rate']:.2f}")
        return metrics

    def _resume(self, run: _StageRun) -> None:
        """Resume an interrupted stage: from the newest checkpoint that loads, with its sample count."""
        if (checkpoint := latest_checkpoint(run.folder)) is not None:
            run.start_from, run.done_steps = str(checkpoint[0]), checkpoint[1]
        done = f"{run.done_steps}/{run.stage.n_timesteps} samples done"
        print(f"{self._header(run)}, {done}, from {run.start_from or 'scratch'}")

    def _set_up(self, run: _StageRun) -> tuple[ZooExperimentManager, BaseAlgorithm]:
        """Set up a stage: the zoo's model (new, carried from the previous stage, or resumed with its replay buffer,
        episode statistics and logs), logging to the stage's ``progress.csv``."""
        hyperparams = {
            **(self.hyperparams or {}),
            **_append_monitor(self.conf_file, self.env_id, run.folder),
            "env_kwargs": run.env_kwargs,
        }
        _cut_logs(run)
        manager = self._manager(run, hyperparams)
        setup = manager.setup_experiment()
        assert setup is not None
        model = setup[0]
        _restore_replay_buffer(run, model, self.trust_model)
        _refill_episode_statistics(run, model)
        if self.on_stage_start is not None:
            self.on_stage_start(run.number, model)
        model.set_logger(resumable_logger(run.folder, stdout=bool(self.verbose)))
        remember_task(model)
        return manager, model

    def _manager(self, run: _StageRun, hyperparams: dict[str, Any]) -> ZooExperimentManager:
        args = _stage_args(
            self.algo, self.env_id, self.conf_file, run.env_kwargs, self.seed,
            curriculum_stage=run.number, trained_agent=run.start_from,
        )  # fmt: skip
        manager = ZooExperimentManager(
            args=args, algo=self.algo, env_id=self.env_id, log_folder=str(self.log_folder),
            n_timesteps=max(run.remaining, 1), eval_freq=self.eval_freq, save_freq=self.save_freq,
            hyperparams=hyperparams, env_kwargs=run.env_kwargs, trained_agent=run.start_from, seed=self.seed,
            verbose=self.verbose, device=self.device, config=self.conf_file,
        )  # fmt: skip
        manager.trust_model = self.trust_model
        manager.use_run_folder(run.folder)  # the curriculum's layout: ENV_k is stage k, resumed in place
        return manager

    def _train(self, run: _StageRun, manager: ZooExperimentManager, model: BaseAlgorithm) -> tuple[bool, float]:
        """Train a stage's remaining samples and save its final model (a checkpoint to resume from on Ctrl-C);
        returns whether the success threshold stopped it and the training seconds."""
        # Not rl_zoo3's ExperimentManager.learn (2.9.2): it restarts the step count (a resumed stage continues it)
        # and swallows KeyboardInterrupt (an interrupted stage writes a checkpoint and stops the curriculum).
        stage = run.stage
        stopper = StopOnSuccess(stage.success_threshold, stage.success_window) if stage.success_threshold else None
        started = time.time()
        try:
            if run.remaining > 0:
                callbacks = [*manager.callbacks, *self.callbacks, *([stopper] if stopper else [])]
                model.learn(
                    run.remaining,
                    callback=callbacks,
                    reset_num_timesteps=run.done_steps == 0,
                    progress_bar=self.progress_bar,
                )
        except KeyboardInterrupt:
            path = save_checkpoint(model, run.folder, replay_buffer=True, log_folder=run.folder)
            print(f"[curriculum] interrupted: checkpoint {path.name}; run again to resume")
            raise
        finally:
            assert model.env is not None
            model.env.close()
        save_model(model, run.model_path)  # atomic; the curriculum saves no replay buffer and refuses VecNormalize
        return bool(stopper and stopper.reached), round(time.time() - started, 1)

    def _evaluate(self, run: _StageRun, model: BaseAlgorithm | None, training: dict[str, Any]) -> dict[str, Any]:
        """Evaluate a stage's final model (``model``, or loaded from its zip) and write its ``metrics.json``."""
        env = gym.make(run.env_id, **run.env_kwargs)
        if model is None:
            model, _, _ = load_model(run.model_path, env, algo=self.algo, trust_model=self.trust_model)
        evaluation = evaluate_bimanual(model, env, n_episodes=self.curriculum.eval_episodes, seed=self.seed)
        env.close()
        metrics = {
            "stage": run.number,
            **dataclasses.asdict(run.stage),
            "num_timesteps": int(model.num_timesteps),
            **training,
            "model": str(run.model_path),
            "evaluation": evaluation,
        }
        atomic_write_text(run.metrics_path, json.dumps(metrics, indent=2))
        return metrics

    def _record(self, results: list[dict[str, Any]]) -> None:
        """Record the run in ``curriculum.json``: its stages and the ones completed."""
        state = {"algo": self.algo, "env": self.env_id, "conf_file": self.conf_file, "seed": self.seed}
        state["stages"] = [dataclasses.asdict(stage) for stage in self.curriculum.stages]
        state["completed"] = [result["stage"] for result in results]
        atomic_write_text(self.root / "curriculum.json", json.dumps(state, indent=2))


def run_curriculum(
    algo: str,
    env_id: str,
    conf_file: str,
    curriculum: Curriculum,
    log_folder: str | Path,
    seed: int = 0,
    save_freq: int = -1,
    eval_freq: int = -1,
    device: str = "auto",
    verbose: int = 1,
    progress_bar: bool = False,
    hyperparams: dict[str, Any] | None = None,
    on_stage_start: Callable[[int, BaseAlgorithm], None] | None = None,
    callbacks: Sequence[BaseCallback] = (),
    trust_model: bool = False,
) -> list[dict[str, Any]]:
    """Train the stages of ``curriculum`` one after the other, resuming where a previous call stopped.

    :param algo: rl_zoo3 algorithm name whose weights carry across object counts (``"dair"``, ``"attention"``)
    :param env_id: bimanual_gym env ID; each stage sets its ``n_objects``
    :param conf_file: zoo config file with the algorithm's hyper-parameters for ``env_id``
    :param curriculum: the stages (see :func:`load_curriculum`)
    :param log_folder: output folder (layout in the module docstring)
    :param seed: random seed of every stage
    :param save_freq: checkpoint (model, replay buffer) every ``save_freq`` samples (``-1``: only on interruption)
    :param eval_freq: rl_zoo3's periodic EvalCallback every ``eval_freq`` samples (``-1``: none)
    :param device: torch device
    :param verbose: verbosity of the zoo and the algorithm
    :param progress_bar: show SB3's progress bar during each stage
    :param hyperparams: hyper-parameters overriding the config's (rl_zoo3's ``--hyperparams``)
    :param on_stage_start: called with the (1-based) stage number and the model before the stage trains
    :param callbacks: more callbacks for every stage (besides the config's, checkpoints and ``success_threshold``)
    :param trust_model: let SB3 unpickle the models and replay buffers the run loads (by default none is unpickled)
    :return: the metrics of every stage
    """
    register_algos()
    entry_env_kwargs = check_run(algo, env_id, conf_file, curriculum, hyperparams)
    return _CurriculumRun(
        algo=algo, env_id=env_id, conf_file=conf_file, curriculum=curriculum, log_folder=log_folder,
        entry_env_kwargs=entry_env_kwargs, seed=seed, save_freq=save_freq, eval_freq=eval_freq, device=device,
        verbose=verbose, progress_bar=progress_bar, hyperparams=hyperparams, on_stage_start=on_stage_start,
        callbacks=callbacks, trust_model=trust_model,
    ).run()  # fmt: skip


def _append_monitor(conf_file: str, env_id: str, folder: Path) -> dict[str, Any]:
    # a resumed stage continues its monitor.csv files (SB3's Monitor overwrites them by default; appending to a new
    # file would leave it without its header)
    monitor_kwargs = load_entry(conf_file, env_id).get("monitor_kwargs") or {}
    resumed = any(folder.glob("*.monitor.csv"))
    return {"monitor_kwargs": {**monitor_kwargs, "override_existing": not resumed}}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="dair", help="zoo algorithm name whose weights carry (dair, attention)")
    parser.add_argument("--env", required=True, help="bimanual_gym env ID")
    parser.add_argument("--conf-file", required=True, help="zoo config with the algorithm's hyper-parameters")
    parser.add_argument("--curriculum", required=True, help="curriculum file (zoo_configs/curriculum.yml)")
    parser.add_argument("-f", "--log-folder", default="logs/curriculum", help="output folder")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save-freq", type=int, default=-1, help="checkpoint every N samples (-1: on interrupt)")
    parser.add_argument("--eval-freq", type=int, default=-1, help="rl_zoo3 EvalCallback every N samples (-1: none)")
    parser.add_argument("--device", default="auto")
    add_threads_arg(parser, default=-1)
    parser.add_argument("--verbose", type=int, default=1)
    parser.add_argument("-P", "--progress", action="store_true", help="show a progress bar per stage")
    parser.add_argument("-params", "--hyperparams", nargs="+", default=[], help="overrides, e.g. batch_size:64")
    parser.add_argument(
        "--trust-model",
        action="store_true",
        help="let SB3 unpickle the models and replay buffers the run loads (runs code from them; by default none is)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        set_threads(args)
        overrides = parse_pairs(args.hyperparams, ":", "-params")  # the zoo's syntax key:value, never eval'd
        curriculum = load_curriculum(args.curriculum, args.env)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    results = run_curriculum(
        args.algo,
        args.env,
        args.conf_file,
        curriculum,
        args.log_folder,
        seed=args.seed,
        save_freq=args.save_freq,
        eval_freq=args.eval_freq,
        device=args.device,
        verbose=args.verbose,
        progress_bar=args.progress,
        hyperparams=overrides,
        trust_model=args.trust_model,
    )
    for result in results:
        success = result["evaluation"]["success_rate"]
        print(f"stage {result['stage']}: {result['n_objects']} objects, success {success:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
