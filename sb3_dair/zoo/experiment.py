"""rl_zoo3's ExperimentManager with the additions bimanual_gym runs need."""

from __future__ import annotations

import os
from typing import Any

from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.utils import ALGOS
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import configure
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import VecEnv

import bimanual_gym
from sb3_dair.dair.sac import SAC
from sb3_dair.dair.transfer import transfer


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
    """

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        command_line, self.env_kwargs = self.env_kwargs, {}  # keep rl_zoo3 from replacing the config's env_kwargs
        hyperparams, saved_hyperparams = super().read_hyperparameters()
        self.env_kwargs = command_line
        if command_line:
            merged = {**(hyperparams.get("env_kwargs") or {}), **command_line}
            hyperparams["env_kwargs"] = saved_hyperparams["env_kwargs"] = merged
        return hyperparams, saved_hyperparams

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> tuple:
        processed = super()._preprocess_hyperparams(hyperparams)
        # rl_zoo3 2.9 gives the evaluation env (EvalCallback, Optuna trials) the env_kwargs of the command line only,
        # not those of the config: its env would have the default number of objects, another observation space.
        if self._eval_env_kwargs_args is None:
            self.eval_env_kwargs = self.env_kwargs
        # rl_zoo3 logs is_success in monitor.csv for its own robotics packages only
        if not self.monitor_kwargs and self.env_name.gym_id in bimanual_gym.ENV_IDS:
            self.monitor_kwargs = dict(info_keywords=("is_success",))
        return processed

    def _save_config(self, saved_hyperparams: dict[str, Any]) -> None:
        # args.yml is where record_video reads env_kwargs from (enjoy also reads config.yml): record the ones used.
        if getattr(self.args, "env_kwargs", None) is None:
            self.args.env_kwargs = self.env_kwargs or None
        super()._save_config(saved_hyperparams)

    def learn(self, model: BaseAlgorithm) -> None:
        if self.tensorboard_log is None:
            formats = ["stdout", "csv"] if self.verbose > 0 else ["csv"]
            model.set_logger(configure(self.save_path, formats))
        super().learn(model)

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        data, _, _ = load_from_zip_file(self.trained_agent, device="cpu", load_data=True)
        assert data is not None
        if not issubclass(ALGOS[self.algo], SAC) or data["observation_space"] == env.observation_space:
            return super()._load_pretrained_agent(hyperparams, env)
        print(f"Carrying the weights of {self.trained_agent} to {self.env_kwargs or 'the default env'}")
        kwargs = {key: value for key, value in hyperparams.items() if key not in ("policy", "policy_kwargs")}
        model = transfer(
            self.trained_agent,
            env,
            device=self.device,
            seed=self.seed,
            tensorboard_log=self.tensorboard_log,
            verbose=self.verbose,
            **kwargs,
        )
        if os.path.exists(os.path.join(os.path.dirname(self.trained_agent), "replay_buffer.pkl")):
            print("Not loading the replay buffer: its transitions have another number of objects")
        return model
