"""Curriculum training over the number of objects (paper section 5.3, appendix Table 4), declared in a config file.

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

Running the same command again resumes: completed stages (with ``metrics.json``) are skipped and an interrupted stage
continues from its latest checkpoint with the remaining budget (the replay buffer restarts empty).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure

from sb3_dair.evaluation import evaluate_bimanual
from sb3_dair.zoo.config import read_yaml


@dataclasses.dataclass(frozen=True)
class Stage:
    """One curriculum stage.

    :param n_objects: number of objects (interaction regions) of the stage's task
    :param n_timesteps: sample budget of the stage
    :param success_threshold: end the stage early once the training success rate over the last ``success_window``
        episodes reaches this value (``None``: always use the whole budget)
    :param success_window: number of training episodes averaged for ``success_threshold``
    :param env_kwargs: other env arguments of this stage (added to the zoo entry's ``env_kwargs``)
    """

    n_objects: int
    n_timesteps: int
    success_threshold: float | None = None
    success_window: int = 100
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_timesteps", int(self.n_timesteps))
        if self.n_objects < 1 or self.n_timesteps < 1:
            raise ValueError(f"n_objects and n_timesteps must be >= 1, got {self}")
        if self.success_threshold is not None and not 0 < self.success_threshold <= 1:
            raise ValueError(f"success_threshold must be in (0, 1], got {self.success_threshold}")


@dataclasses.dataclass(frozen=True)
class Curriculum:
    """The stages of one env and the number of evaluation episodes after each stage."""

    stages: tuple[Stage, ...]
    eval_episodes: int = 50


def load_curriculum(path: str | Path, env_id: str) -> Curriculum:
    """Read the curriculum of ``env_id`` from a curriculum file; raises ``ValueError`` on unknown or invalid keys."""
    content = read_yaml(path)
    if env_id not in content:
        raise ValueError(f"{path}: no curriculum for {env_id} (has: {sorted(content)})")
    entry = dict(content[env_id])
    unknown = set(entry) - {field.name for field in dataclasses.fields(Curriculum)}
    stage_keys = {field.name for field in dataclasses.fields(Stage)}
    stages = []
    for index, stage in enumerate(entry.pop("stages", None) or []):
        unknown |= {f"stages[{index}].{key}" for key in set(stage) - stage_keys}
        if not unknown:
            stages.append(Stage(**stage))
    if unknown:
        raise ValueError(f"{path}: {env_id}: unknown key(s) {sorted(unknown)}")
    if not stages:
        raise ValueError(f"{path}: {env_id}: no stages")
    return Curriculum(stages=tuple(stages), **entry)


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


def latest_checkpoint(folder: Path) -> tuple[Path, int] | None:
    """The checkpoint with the most steps in ``folder`` (``rl_model_<steps>_steps.zip``) and its step count."""
    found = [
        (int(match.group(1)), path)
        for path in folder.glob("rl_model_*_steps.zip")
        if (match := _CHECKPOINT.search(path.name))
    ]
    if not found:
        return None
    steps, path = max(found)
    return path, steps


def _stage_args(
    algo: str, env_id: str, conf_file: str, env_kwargs: dict, seed: int, **extra: Any
) -> argparse.Namespace:
    # The fields the zoo saves in args.yml and that its enjoy / record_video read back (env_kwargs).
    return argparse.Namespace(algo=algo, env=env_id, conf_file=conf_file, env_kwargs=env_kwargs, seed=seed, **extra)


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
) -> list[dict[str, Any]]:
    """Train the stages of ``curriculum`` one after the other, resuming where a previous call stopped.

    :param algo: rl_zoo3 algorithm name whose weights carry across object counts (``"dair"``, ``"attention"``)
    :param env_id: bimanual_gym env ID; each stage sets its ``n_objects``
    :param conf_file: zoo config file with the algorithm's hyper-parameters for ``env_id``
    :param curriculum: the stages (see :func:`load_curriculum`)
    :param log_folder: output folder (layout in the module docstring)
    :param seed: random seed of every stage
    :param save_freq: checkpoint every ``save_freq`` samples (``-1``: only on interruption)
    :param eval_freq: rl_zoo3's periodic EvalCallback every ``eval_freq`` samples (``-1``: none)
    :param device: torch device
    :param verbose: verbosity of the zoo and the algorithm
    :param progress_bar: show SB3's progress bar during each stage
    :param hyperparams: hyper-parameters overriding the config's (rl_zoo3's ``--hyperparams``)
    :param on_stage_start: called with the (1-based) stage number and the model before the stage trains
    :param callbacks: more callbacks for every stage (besides the config's, checkpoints and ``success_threshold``)
    :return: the metrics of every stage
    """
    from sb3_dair.zoo.experiment import ZooExperimentManager
    from sb3_dair.zoo.registration import register_algos

    register_algos()
    root = Path(log_folder) / algo
    root.mkdir(parents=True, exist_ok=True)
    state_path = root / "curriculum.json"
    state: dict[str, Any] = {"algo": algo, "env": env_id, "conf_file": conf_file, "seed": seed}
    state["stages"] = [dataclasses.asdict(stage) for stage in curriculum.stages]
    results: list[dict[str, Any]] = []
    previous_model = ""
    for number, stage in enumerate(curriculum.stages, start=1):
        folder = root / f"{env_id}_{number}"
        model_path, metrics_path = folder / f"{env_id}.zip", folder / "metrics.json"
        header = f"[curriculum] stage {number}/{len(curriculum.stages)}: {stage.n_objects} object(s)"
        if metrics_path.exists():
            print(f"{header}: done before, skipped ({metrics_path})")
            results.append(json.loads(metrics_path.read_text()))
            previous_model = str(model_path)
            continue
        start_from, done_steps = previous_model, 0
        if (checkpoint := latest_checkpoint(folder)) is not None:
            start_from, done_steps = str(checkpoint[0]), checkpoint[1]
        remaining = stage.n_timesteps - done_steps
        print(f"{header}, {done_steps}/{stage.n_timesteps} samples done, starting from {start_from or 'scratch'}")
        env_kwargs = {**_entry_env_kwargs(conf_file, env_id), **stage.env_kwargs, "n_objects": stage.n_objects}
        args = _stage_args(algo, env_id, conf_file, env_kwargs, seed, curriculum_stage=number, trained_agent=start_from)
        manager = ZooExperimentManager(
            args,
            algo,
            env_id,
            str(log_folder),
            n_timesteps=max(remaining, 1),
            eval_freq=eval_freq,
            save_freq=save_freq,
            hyperparams={**(hyperparams or {}), "env_kwargs": env_kwargs},
            env_kwargs=env_kwargs,
            trained_agent=start_from,
            seed=seed,
            verbose=verbose,
            device=device,
            config=conf_file,
        )
        manager.save_path, manager.params_path = str(folder), str(folder / env_id)
        setup = manager.setup_experiment()
        assert setup is not None
        model = setup[0]
        if done_steps:  # the checkpoint has no replay buffer: collect learning_starts samples again before updates
            model.learning_starts += model.num_timesteps  # type: ignore[attr-defined]
        if on_stage_start is not None:
            on_stage_start(number, model)
        stopper = StopOnSuccess(stage.success_threshold, stage.success_window) if stage.success_threshold else None
        model.set_logger(configure(str(folder), ["stdout", "csv"] if verbose else ["csv"]))
        started = time.time()
        try:
            if remaining > 0:
                stage_callbacks = [*manager.callbacks, *callbacks, *([stopper] if stopper else [])]
                model.learn(
                    remaining, callback=stage_callbacks, reset_num_timesteps=done_steps == 0, progress_bar=progress_bar
                )
        except KeyboardInterrupt:
            model.save(folder / f"rl_model_{model.num_timesteps}_steps")
            print(f"[curriculum] interrupted: checkpoint rl_model_{model.num_timesteps}_steps.zip; run again to resume")
            raise
        finally:
            assert model.env is not None
            model.env.close()
        manager.save_trained_model(model)
        env = gym.make(env_id, **env_kwargs)
        evaluation = evaluate_bimanual(model, env, n_episodes=curriculum.eval_episodes, seed=seed)
        env.close()
        metrics = {
            "stage": number,
            **dataclasses.asdict(stage),
            "num_timesteps": int(model.num_timesteps),
            "stopped_at_threshold": bool(stopper and stopper.reached),
            "train_seconds": round(time.time() - started, 1),
            "model": str(model_path),
            "evaluation": evaluation,
        }
        metrics_path.write_text(json.dumps(metrics, indent=2))
        print(f"[curriculum] stage {number} done: success {evaluation['success_rate']:.2f} -> {metrics_path}")
        results.append(metrics)
        previous_model = str(model_path)
        state["completed"] = [result["stage"] for result in results]
        state_path.write_text(json.dumps(state, indent=2))
    state["completed"] = [result["stage"] for result in results]
    state_path.write_text(json.dumps(state, indent=2))
    return results


def _entry_env_kwargs(conf_file: str, env_id: str) -> dict[str, Any]:
    return dict(read_yaml(conf_file)[env_id].get("env_kwargs") or {})


def main(argv: Sequence[str] | None = None) -> int:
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
    parser.add_argument("--num-threads", type=int, default=-1, help="torch threads (-1: torch's default)")
    parser.add_argument("--verbose", type=int, default=1)
    parser.add_argument("-P", "--progress", action="store_true", help="show a progress bar per stage")
    parser.add_argument("-params", "--hyperparams", nargs="+", default=[], help="overrides, e.g. batch_size:64")
    args = parser.parse_args(argv)
    if args.num_threads > 0:
        import torch

        torch.set_num_threads(args.num_threads)
    overrides = {}
    for item in args.hyperparams:  # the zoo's StoreDict syntax: key:python-value
        key, _, value = item.partition(":")
        overrides[key] = eval(value)
    results = run_curriculum(
        args.algo,
        args.env,
        args.conf_file,
        load_curriculum(args.curriculum, args.env),
        args.log_folder,
        seed=args.seed,
        save_freq=args.save_freq,
        eval_freq=args.eval_freq,
        device=args.device,
        verbose=args.verbose,
        progress_bar=args.progress,
        hyperparams=overrides,
    )
    for result in results:
        success = result["evaluation"]["success_rate"]
        print(f"stage {result['stage']}: {result['n_objects']} objects, success {success:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
