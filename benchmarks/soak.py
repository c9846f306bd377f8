"""Soak test: DAIR trained for hours on a point task and a Fetch task, watching for numerical and simulator trouble.

    python benchmarks/soak.py [--hours 1.0] [--threads 1] [--seed 0] [--output soak.json]

Trains ``sb3_dair.SAC`` with ``cpu_preset()`` for ``--hours`` on the CPU-sized point task (``CPU_ENV_ID`` with
``cpu_env_kwargs()``, ``CPU_N_ENVS`` envs) and for half of that on ``BimanualRearrange-v0`` with one block (the issue's
1 h + 0.5 h by default). Every ``--check-every`` vectorised steps it counts non-finite values in the observations
(every step), in the logged training losses and in the policy parameters, records the per-agent temperatures and the
process's resident memory; MuJoCo's warning counters are summed over all episodes (they reset with every episode).

Prints (and optionally writes) one JSON object per task: steps and gradient updates reached, the counts, the
temperature range, and RSS at the start of training, at the end and its growth (the replay buffer's pages fill in as
it grows, so compare the growth with ``replay_buffer_allocated_mb``).
"""

from __future__ import annotations

import argparse
import math
import resource
import time
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from json_report import print_and_write
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from bimanual_gym.diagnostics import warning_counts
from sb3_dair import CPU_ENV_ID, SAC, cpu_env_kwargs, cpu_preset
from sb3_dair.dair.presets import CPU_N_ENVS
from sb3_dair.validation import positive_float, positive_int

FETCH_TASK = ("BimanualRearrange-v0", {"n_objects": 1})


class MujocoWarningCounter(gym.Wrapper):
    """Sums MuJoCo's warning counters over episodes (MuJoCo clears them on every reset)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.totals: Counter[str] = Counter()

    def reset(self, **kwargs: Any):
        self.totals.update(warning_counts(self.env.unwrapped.data))
        return self.env.reset(**kwargs)

    def counts(self) -> Counter[str]:
        return self.totals + Counter(warning_counts(self.env.unwrapped.data))


def resident_mb() -> float:
    """Current resident set size of this process, MB (Linux ``/proc``; peak RSS elsewhere)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * resource.getpagesize() / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def non_finite(values: Any) -> int:
    return int(np.size(values) - np.count_nonzero(np.isfinite(values)))


class SoakMonitor(BaseCallback):
    """Stops training after ``seconds`` and gathers the soak figures."""

    def __init__(self, seconds: float, check_every: int) -> None:
        super().__init__()
        self.seconds, self.check_every = seconds, check_every
        self.figures: dict[str, Any] = {}

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()
        self.rss_start = resident_mb()
        self.rss_max = self.rss_start
        self.temperature = [math.inf, -math.inf]
        self.counts = Counter(observation_values=0, non_finite_observations=0, loss_values=0, non_finite_losses=0,
                              parameter_checks=0, non_finite_parameters=0)  # fmt: skip

    def _on_step(self) -> bool:
        observations = self.locals["new_obs"]
        self.counts["observation_values"] += sum(np.size(v) for v in observations.values())
        self.counts["non_finite_observations"] += sum(non_finite(v) for v in observations.values())
        losses = [v for k, v in self.model.logger.name_to_value.items() if k.startswith("train/")]
        self.counts["loss_values"] += len(losses)
        self.counts["non_finite_losses"] += non_finite(np.array(losses, dtype=float))
        if self.n_calls % self.check_every == 0:
            self._check()
        return time.perf_counter() - self.start < self.seconds

    def _check(self) -> None:
        with th.no_grad():
            self.counts["parameter_checks"] += 1
            self.counts["non_finite_parameters"] += sum(
                int((~th.isfinite(p)).sum()) for p in self.model.policy.parameters()
            )
            temperatures = th.exp(self.model.log_ent_coef).cpu().numpy()
        self.temperature = [min(self.temperature[0], float(temperatures.min())),
                            max(self.temperature[1], float(temperatures.max()))]  # fmt: skip
        self.rss_max = max(self.rss_max, resident_mb())

    def _on_training_end(self) -> None:
        self._check()
        rss_end = resident_mb()
        warnings = sum((env.counts() for env in self.training_env.envs), Counter())
        buffer = self.model.replay_buffer
        self.figures = {
            "seconds": round(time.perf_counter() - self.start, 1),
            "env_steps": int(self.model.num_timesteps),
            "gradient_updates": int(self.model._n_updates),
            **dict(self.counts),
            "mujoco_warnings": dict(warnings),
            "temperature_range": [round(t, 5) for t in self.temperature],
            "rss_start_mb": round(self.rss_start, 1),
            "rss_end_mb": round(rss_end, 1),
            "rss_max_mb": round(self.rss_max, 1),
            "rss_growth_mb": round(rss_end - self.rss_start, 1),
            "replay_buffer_transitions": int(buffer.size() * buffer.n_envs),
            "replay_buffer_allocated_mb": round(sum(np.asarray(a).nbytes for a in vars(buffer).values()
                                          if isinstance(a, np.ndarray)) / 2**20
                                      + sum(a.nbytes for d in (buffer.observations, buffer.next_observations)
                                            for a in d.values()) / 2**20, 1),
        }  # fmt: skip


def soak(env_id: str, env_kwargs: dict, hours: float, seed: int, check_every: int) -> dict[str, Any]:
    env = make_vec_env(env_id, n_envs=CPU_N_ENVS, seed=seed, env_kwargs=env_kwargs, wrapper_class=MujocoWarningCounter)
    model = SAC("DairPolicy", env, seed=seed, device="cpu", **cpu_preset())
    monitor = SoakMonitor(hours * 3600, check_every)
    model.learn(total_timesteps=10**12, callback=monitor)
    env.close()
    return {"env_id": env_id, "env_kwargs": env_kwargs, "hours": hours, **monitor.figures}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=positive_float, default=1.0, help="point task hours (Fetch task: half)")
    parser.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--check-every", type=positive_int, default=500, help="vectorised steps between checks")
    parser.add_argument("--output", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    results = {
        "hours": args.hours,
        "threads": args.threads,
        "tasks": [
            soak(CPU_ENV_ID, cpu_env_kwargs(), args.hours, args.seed, args.check_every),
            soak(FETCH_TASK[0], FETCH_TASK[1], args.hours / 2, args.seed, args.check_every),
        ],
    }
    print_and_write(results, args.output)


if __name__ == "__main__":
    main()
