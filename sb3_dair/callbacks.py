"""SB3 callbacks that log the paper's criteria (domination, conflict, finish steps) during training."""

from __future__ import annotations

from collections import deque

from stable_baselines3.common.callbacks import BaseCallback

from bimanual_gym.metrics import DEFAULT_CONFLICT_DISTANCE, EpisodeMetrics, episode_metrics, summarize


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
            if "interacting" not in info:
                raise ValueError(
                    "BimanualMetricsCallback needs the step info of a bimanual_gym env (key 'interacting' missing)"
                )
            self._running[index].append(info)
            if done:
                self.episodes.append(episode_metrics(self._running[index], self.conflict_distance))
                self._running[index] = []
                finished = True
        if finished:  # recorded before SB3 dumps its episode-end logs in this same step
            self._record()
        return True

    def _record(self) -> None:
        summary = summarize(self.episodes)
        for key in ("domination_rate", "conflict_rate", "contact_rate", "finish_steps"):
            self.logger.record(f"rollout/{key}", summary[key])
        self.logger.record("rollout/untouched_episodes", summary["untouched_episodes"])
