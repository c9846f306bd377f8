"""rl_zoo3's ExperimentManager with the additions bimanual_gym runs need."""

from __future__ import annotations

import os
from typing import Any

from rl_zoo3.exp_manager import ExperimentManager
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecEnv

import bimanual_gym
from sb3_dair.callbacks import AtomicCheckpointCallback
from sb3_dair.dair.sac import SAC
from sb3_dair.dair.transfer import transfer
from sb3_dair.tools.args import parse_config_strings
from sb3_dair.tools.files import atomic_write
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.run_files import load_replay_buffer
from sb3_dair.tools.slim_model import save_model
from sb3_dair.tools.task_record import check_task, remember_task
from sb3_dair.zoo.config import EVALUATED_KEYS, zoo_algo_class


class ZooExperimentManager(ExperimentManager):
    """:class:`rl_zoo3.exp_manager.ExperimentManager` that

    - writes SB3's logger output as ``progress.csv`` into the run folder (beside ``monitor.csv``, the model and
      ``config.yml``) unless ``--tensorboard-log`` is given, so the ``rollout/*`` metrics of
      :class:`~sb3_dair.callbacks.BimanualMetricsCallback` are kept with the run;
    - continues training a DAIR / Attention model (``--trained-agent``) on the same task with another number of
      objects through :func:`sb3_dair.transfer` (weights, optimiser states and temperatures carried, empty replay
      buffer): one curriculum stage (``-i stage1.zip --env-kwargs n_objects:2``). With the same number of objects it
      is rl_zoo3's usual continuation (replay buffer included when saved);
    - merges ``--env-kwargs`` into the config's ``env_kwargs`` (the command line wins key by key) where rl_zoo3
      replaces them, so that ``--env-kwargs n_objects:2`` keeps the rest of the task configuration (e.g. the
      CPU-sized geometry of ``zoo_configs/*_cpu.yml``);
    - gives the evaluation env the config's ``env_kwargs`` and records them in ``args.yml`` (read by
      ``record_video``), where rl_zoo3 2.9 only uses those of the command line;
    - logs ``is_success`` in ``monitor.csv`` on bimanual_gym tasks (``monitor_kwargs=dict(info_keywords=
      ("is_success",))`` unless the config sets ``monitor_kwargs``), as rl_zoo3 does for its robotics envs.
    - never ``eval``s the config's strings (``policy_kwargs``, ``replay_buffer_class``, ``normalize``, ...): they are
      parsed with :func:`sb3_dair.tools.args.parse_value` before rl_zoo3 would;
    - loads ``--trained-agent`` without running its pickles (:meth:`sb3_dair.tools.model_zip.ModelFile.load`; the
      replay buffer through a restricted unpickler) unless ``trust_model``, and refuses one that records another task
      or is slim (policy-only: no optimiser states to continue with);
    - writes checkpoints (with replay buffer and VecNormalize statistics) and the final model atomically, and records
      the task in every model it saves.

    :param trust_model: let SB3 unpickle ``--trained-agent`` (``python -m sb3_dair.zoo train --trust-model``)
    """

    trust_model: bool = False

    def use_run_folder(self, folder: str | os.PathLike) -> None:
        """Write this run into ``folder`` (model, logs, checkpoints; ``config.yml`` in ``folder/ENV``) instead of the
        zoo's next free ``LOG/ALGO/ENV_<n>``. Call it before :meth:`setup_experiment`.

        rl_zoo3 2.9.2 has no argument for this: its constructor derives ``save_path`` (and ``params_path`` under it)
        from ``log_folder``, the algorithm and the next free run number, and everything after reads them; the
        curriculum's stage ``k`` is ``ENV_k`` whatever else the folder holds, and an interrupted stage continues in
        its own folder.
        """
        self.save_path = str(folder)
        self.params_path = os.path.join(self.save_path, str(self.env_name))

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        # Everything sb3_dair adds to the hyper-parameters happens here, in rl_zoo3's public step: setup_experiment
        # hands the result to rl_zoo3's own preprocessing and config writing unchanged.
        command_line, self.env_kwargs = self.env_kwargs, {}  # keep rl_zoo3 from replacing the config's env_kwargs
        hyperparams, saved_hyperparams = super().read_hyperparameters()
        self.env_kwargs = command_line
        if command_line:
            merged = {**(hyperparams.get("env_kwargs") or {}), **command_line}
            hyperparams["env_kwargs"] = saved_hyperparams["env_kwargs"] = merged
        # strings rl_zoo3 would eval() are parsed safely first (it evals only values that are still strings)
        hyperparams = parse_config_strings(hyperparams, EVALUATED_KEYS, f"{self.config or 'config'}: {self.env_name}")
        self._use_env_kwargs(hyperparams.get("env_kwargs", self.env_kwargs))
        # rl_zoo3 logs is_success in monitor.csv for its own robotics packages only
        if not hyperparams.get("monitor_kwargs") and self.env_name.gym_id in bimanual_gym.ENV_IDS:
            hyperparams["monitor_kwargs"] = dict(info_keywords=("is_success",))
        return hyperparams, saved_hyperparams

    def _use_env_kwargs(self, env_kwargs: dict[str, Any] | None) -> None:
        # The env_kwargs rl_zoo3 will train with (the config's, merged with the command line's). rl_zoo3 2.9 gives the
        # evaluation env (EvalCallback, Optuna trials) only those of the command line, so its env would have the
        # default number of objects, another observation space; rl_zoo3 has no public record of whether
        # --eval-env-kwargs was given (its private _eval_env_kwargs_args).
        if self._eval_env_kwargs_args is None:
            self.eval_env_kwargs = env_kwargs  # type: ignore[assignment]
        # args.yml is where record_video reads env_kwargs from (enjoy also reads config.yml): record the ones used
        if getattr(self.args, "env_kwargs", None) is None:
            self.args.env_kwargs = env_kwargs or None

    def create_callbacks(self) -> None:
        super().create_callbacks()
        self.callbacks = [self._atomic(callback) for callback in self.callbacks]

    @staticmethod
    def _atomic(callback: Any) -> Any:
        # rl_zoo3's checkpoints, written atomically and with the replay buffer and VecNormalize statistics
        if type(callback) is not CheckpointCallback:
            return callback
        return AtomicCheckpointCallback(
            callback.save_freq,
            callback.save_path,
            callback.name_prefix,
            save_replay_buffer=True,
            save_vecnormalize=True,
            verbose=callback.verbose,
            log_folder=callback.save_path,  # the run folder: progress.csv and the monitor files
        )

    def learn(self, model: BaseAlgorithm) -> None:
        remember_task(model)  # every model saved from this run (checkpoints included) records its task
        if self.tensorboard_log is None:
            formats = ["stdout", "csv"] if self.verbose > 0 else ["csv"]
            model.set_logger(configure(self.save_path, formats))
        super().learn(model)

    def save_trained_model(self, model: BaseAlgorithm) -> None:
        print(f"Saving to {self.save_path}")
        remember_task(model)
        save_model(model, os.path.join(self.save_path, f"{self.env_name}.zip"))
        if hasattr(model, "save_replay_buffer") and self.save_replay_buffer:
            atomic_write(os.path.join(self.save_path, "replay_buffer.pkl"), model.save_replay_buffer)
        if self.normalize:
            statistics = model.get_vec_normalize_env()
            assert statistics is not None
            atomic_write(os.path.join(self.params_path, "vecnormalize.pkl"), statistics.save)

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        # rl_zoo3's own version unpickles the zip and the replay buffer; this one reads no pickle unless trusted.
        # A private override: rl_zoo3 2.9.2's setup_experiment loads --trained-agent through this method and has no
        # public hook for it (a model loaded after setup_experiment would come after one built from scratch, which
        # draws from the seeded random generators).
        file = ModelFile.open(self.trained_agent)  # read once, for the checks and the loading
        file.require_full("continue training (-i / --trained-agent)")
        check_task(file.raw, env, file.path)
        kwargs = {key: value for key, value in hyperparams.items() if key not in ("policy", "policy_kwargs")}
        common = dict(device=self.device, trust_model=self.trust_model, seed=self.seed, verbose=self.verbose)
        common["tensorboard_log"] = self.tensorboard_log
        buffer_path = os.path.join(os.path.dirname(self.trained_agent), "replay_buffer.pkl")
        algo_class = zoo_algo_class(self.algo)
        if issubclass(algo_class, SAC) and file.observation_space != env.observation_space:
            print(f"Carrying the weights of {self.trained_agent} to {self.env_kwargs or 'the default env'}")
            if os.path.exists(buffer_path):
                print("Not loading the replay buffer: its transitions have another number of objects")
            return transfer(file, env, **common, **kwargs)
        print("Loading pretrained agent")
        model = file.load(algo_class, env, **common, **kwargs)
        if os.path.exists(buffer_path):
            print("Loading replay buffer")
            if self.trust_model:
                model.load_replay_buffer(buffer_path, truncate_last_traj=self.truncate_last_trajectory)  # type: ignore
            else:
                load_replay_buffer(model, buffer_path, truncate_last_traj=self.truncate_last_trajectory)
        return model
