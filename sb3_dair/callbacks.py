"""SB3 callbacks that log the paper's criteria (domination, conflict, finish steps) during training.

- :class:`BimanualMetricsCallback`: the training episodes' criteria under ``rollout/``.
- :class:`BimanualEvalCallback`: SB3's :class:`~stable_baselines3.common.callbacks.EvalCallback` (periodic
  deterministic episodes on a separate env, ``eval/mean_reward``, ``eval/success_rate``, best-model saving) that also
  logs the criteria of its evaluation episodes under ``eval/``.
- :class:`AtomicCheckpointCallback`: SB3's ``CheckpointCallback`` whose files survive a kill mid-write.
"""

from __future__ import annotations

from collections import deque
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.logger import Logger

from bimanual_gym.metrics import DEFAULT_CONFLICT_DISTANCE, EpisodeMetrics, episode_metrics, summarize
from sb3_dair.tools.files import save_checkpoint

#: the criteria both callbacks log (success rate is SB3's own ``rollout/success_rate`` / ``eval/success_rate``)
LOGGED_KEYS = ("domination_rate", "conflict_rate", "contact_rate", "finish_steps", "untouched_episodes")


def _check_info(info: dict[str, Any], owner: str) -> None:
    if "interacting" not in info:
        raise ValueError(f"{owner} needs the step info of a bimanual_gym env (key 'interacting' missing)")


def _record(logger: Logger, prefix: str, episodes: list[EpisodeMetrics]) -> None:
    summary = summarize(episodes)
    for key in LOGGED_KEYS:
        logger.record(f"{prefix}/{key}", summary[key])


class BimanualMetricsCallback(BaseCallback):
    """Logs ``rollout/domination_rate``, ``rollout/conflict_rate``, ``rollout/contact_rate``, ``rollout/finish_steps``
    and ``rollout/untouched_episodes`` over the last ``window`` finished training episodes.

    Works with any SB3 algorithm on a bimanual_gym env and with any number of envs: each env's step infos are
    gathered until its episode ends. Values are recorded whenever an episode ends, so they reach every logger
    output (stdout, CSV, TensorBoard) in the same dump as SB3's own ``rollout/success_rate``.

    :param window: number of recent episodes averaged (SB3's ``stats_window_size`` default)
    :param conflict_distance: gripper distance below which a step is a conflict step, m
    :param verbose: verbosity
    """

    def __init__(self, window: int = 100, conflict_distance: float = DEFAULT_CONFLICT_DISTANCE, verbose: int = 0):
        super().__init__(verbose)
        self.conflict_distance = conflict_distance
        self.episodes: deque[EpisodeMetrics] = deque(maxlen=window)
        self._running: list[list[dict]] = []

    def _on_training_start(self) -> None:
        self._running = [[] for _ in range(self.training_env.num_envs)]

    def _on_step(self) -> bool:
        finished = False
        for index, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"], strict=True)):
            _check_info(info, type(self).__name__)
            self._running[index].append(info)
            if done:
                self.episodes.append(episode_metrics(self._running[index], self.conflict_distance))
                self._running[index] = []
                finished = True
        if finished:  # recorded before SB3 dumps its episode-end logs in this same step
            _record(self.logger, "rollout", list(self.episodes))
        return True


class BimanualEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` that also logs ``eval/domination_rate``, ``eval/conflict_rate``, ``eval/contact_rate``,
    ``eval/finish_steps`` and ``eval/untouched_episodes`` of every evaluation (``n_eval_episodes`` deterministic
    episodes), in the same dump as ``eval/mean_reward`` and ``eval/success_rate``.

    Everything else is SB3's: evaluation every ``eval_freq`` calls (i.e. ``eval_freq * n_envs`` training steps),
    any number of eval envs (episodes are split among them), ``best_model_save_path`` (the model with the best mean
    reward is saved as ``best_model.zip``), ``log_path`` (``evaluations.npz``), ``callback_on_new_best``.
    Wrap the eval env in a ``Monitor`` as for SB3's callback.

    :param eval_env: a bimanual_gym env or VecEnv to evaluate on
    :param conflict_distance: gripper distance below which a step is a conflict step, m
    :param kwargs: any other argument of :class:`stable_baselines3.common.callbacks.EvalCallback`
    """

    def __init__(self, eval_env: Any, conflict_distance: float = DEFAULT_CONFLICT_DISTANCE, **kwargs: Any):
        super().__init__(eval_env, **kwargs)
        self.conflict_distance = conflict_distance
        #: the criteria of each evaluation (a :func:`bimanual_gym.metrics.summarize` dict), in order
        self.evaluations_metrics: list[dict[str, float | int]] = []
        self._episodes: list[EpisodeMetrics] = []
        self._running: list[list[dict]] = []

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self._episodes = []
            self._running = [[] for _ in range(self.eval_env.num_envs)]
        return super()._on_step()

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        info, index = locals_["info"], locals_["i"]
        _check_info(info, type(self).__name__)
        self._running[index].append(info)
        if locals_["done"]:
            self._episodes.append(episode_metrics(self._running[index], self.conflict_distance))
            self._running[index] = []
            if len(self._episodes) == self.n_eval_episodes:  # the last episode: recorded before EvalCallback dumps
                _record(self.logger, "eval", self._episodes)
                self.evaluations_metrics.append(summarize(self._episodes))


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same arguments, same file names) writing every file atomically, the model zip
    last (:func:`sb3_dair.tools.files.save_checkpoint`): a kill during a save leaves the previous checkpoint intact
    and no torn newest file, and a checkpoint whose zip exists has its replay buffer and VecNormalize files.

    :param log_folder: the folder of the run's ``progress.csv`` / ``*.monitor.csv``: each checkpoint records their row
        counts so that a resume continues them exactly (``None``: no record)
    :param kwargs: the arguments of :class:`~stable_baselines3.common.callbacks.CheckpointCallback`

    A checkpoint due at a step is written once that step is complete: its transition stored and its gradient steps
    done (at the start of the next rollout, or at the end of training). SB3's callback saves in the middle of the
    step, so its replay buffer misses the transition and its counters the updates of the step they include."""

    def __init__(self, *args: Any, log_folder: str | None = None, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.log_folder = log_folder

    def _init_callback(self) -> None:
        super()._init_callback()
        self._due = False

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            self._due = True
        return True

    def _on_rollout_start(self) -> None:
        self._save_if_due()

    def _on_training_end(self) -> None:
        self._save_if_due()

    def _save_if_due(self) -> None:
        if not self._due:
            return
        self._due = False
        path = save_checkpoint(
            self.model,
            self.save_path,
            self.name_prefix,
            replay_buffer=self.save_replay_buffer,
            vecnormalize=self.save_vecnormalize,
            log_folder=self.log_folder,
        )
        if self.verbose >= 2:
            print(f"Saving checkpoint to {path}")
