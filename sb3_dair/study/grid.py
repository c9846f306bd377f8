"""Run a study's grid on Ray: locally by default, on a cluster given its address, with no code change.

Each run is one Ray task (``num_cpus = resources.cpus_per_run``, one torch thread each by default), so a local Ray
with ``resources.num_cpus`` CPUs runs that many side by side and a cluster runs as many as it has CPUs. Finished
runs (``result.json``) are skipped before anything is submitted; unfinished ones resume from their checkpoints (or
warm, from their slim checkpoints, on a machine that lacks the full ones).
Runs write their files themselves, so on a cluster ``output_dir`` must be on storage every node shares.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sb3_dair.study.continuation import with_continues_resolved
from sb3_dair.study.methods import check_study
from sb3_dair.study.run import RESULT_FILE, checkpoint_progress, execute_run_safely, is_finished
from sb3_dair.study.schema import RunSpec, Study, StudyError

# Every run prints its own progress lines; Ray's log deduplication (read when ray is imported) would fold them into
# "repeated Nx across cluster".
os.environ.setdefault("RAY_DEDUP_LOGS", "0")
# A local Ray starts its workers at niceness 15: beside any other job they starve (a run measured here went 22 min
# for 10k steps instead of 2.5), and the train minutes a study reports are wall time. Same priority as the driver,
# unless the user asks otherwise (RAY_worker_niceness=15); a cluster's raylets read their own environment.
os.environ.setdefault("RAY_worker_niceness", "0")


def init_ray(study: Study, address: str | None = None) -> bool:
    """Connect to the Ray cluster at ``address`` (or ``RAY_ADDRESS``), or start a local one with the study's
    ``resources.num_cpus``. Returns whether this call started Ray (and should shut it down)."""
    import ray

    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        ray.init(address=address, include_dashboard=False)
    else:
        ray.init(num_cpus=study.resources["num_cpus"], include_dashboard=False)
    return True


def pending_runs(
    study: Study,
    output_dir: str | Path,
    seeds: Sequence[int] | None = None,
    methods: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> list[RunSpec]:
    """The unfinished runs of ``study`` (of ``seeds``, ``methods`` and ``tasks`` only, where given) in the order they
    are submitted: first the runs that have a checkpoint to resume, then the others, each seed by seed and, within a
    seed, task by task (every method of a task before the next task), so that a grid stopped halfway has comparable
    methods on every task, and a resumed grid goes on with the runs it had started instead of starting new ones
    while those wait for a free CPU. Ray starts tasks in about the order they are submitted.

    :raises StudyError: if ``seeds``, ``methods`` or ``tasks`` names one the study does not have
    """
    output = Path(output_dir)
    pending = [run for run in selected_runs(study, seeds, methods, tasks) if not is_finished(run, output)]
    # a stable sort: grid order within the started runs and within the others
    return sorted(pending, key=lambda run: (checkpoint_progress(run, output) or {}).get("status") != "unfinished")


def selected_runs(
    study: Study,
    seeds: Sequence[int] | None = None,
    methods: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> list[RunSpec]:
    """The runs of ``study`` of the given seeds, methods and tasks (each: all where ``None``), in submission order
    (see :func:`pending_runs`).

    :raises StudyError: if a filter names a seed, method or task the study does not have
    """
    chosen_seeds = _chosen(study, "seeds", seeds, list(study.seeds))
    chosen_methods = _chosen(study, "methods", methods, list(study.methods))
    chosen_tasks = _chosen(study, "tasks", tasks, list(study.tasks))
    order, task_order = list(study.seeds), list(study.tasks)
    return sorted(
        (
            run
            for run in study.runs()
            if run.seed in chosen_seeds and run.method.name in chosen_methods and run.task.name in chosen_tasks
        ),
        key=lambda run: (order.index(run.seed), task_order.index(run.task.name)),
    )


def _chosen(study: Study, name: str, given: Sequence[Any] | None, allowed: list[Any]) -> set[Any]:
    unknown = sorted(set(given or ()) - set(allowed))
    if unknown:
        raise StudyError(f"{name}: {unknown} are not {name} of study {study.name!r} (its {name}: {allowed})")
    return set(given) if given else set(allowed)


def run_study(
    study: Study,
    output_dir: str | Path | None = None,
    address: str | None = None,
    seeds: Sequence[int] | None = None,
    methods: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Run every unfinished run of ``study`` on Ray and return all runs' results (finished or failed), grid order.

    :param study: a validated study
    :param output_dir: output folder (default: the study's ``output_dir``)
    :param address: Ray cluster address (``ray://host:10001`` or ``auto``); default ``RAY_ADDRESS``, else local
    :param seeds: run only these seeds of the study (default: all), e.g. to share a grid out over machines or
        sessions that each have time for part of it; the result list then holds only their runs
    :param methods: run only these methods of the study (default: all)
    :param tasks: run only these tasks of the study (default: all)
    """
    import json

    import ray

    output = Path(output_dir or study.output_dir)
    study = with_continues_resolved(study, output_dir)
    pending = pending_runs(study, output, seeds, methods, tasks)
    check_study(study)  # a setting no model accepts fails here, before any run starts
    chosen_keys = {run.key for run in selected_runs(study, seeds, methods, tasks)}
    runs = [run for run in study.runs() if run.key in chosen_keys]  # results in grid order
    chosen = "".join(
        f" of {name} {', '.join(map(str, sorted(set(values))))}"
        for name, values in (("seed(s)", seeds), ("method(s)", methods), ("task(s)", tasks))
        if values
    )
    print(f"[study {study.name}] {len(runs)} runs{chosen}, {len(runs) - len(pending)} finished before, {len(pending)} "
          f"to run -> {output}", flush=True)  # fmt: skip
    results: dict[str, dict[str, Any]] = {}
    if pending:
        started_ray = init_ray(study, address)
        resources = study.resources
        remote = ray.remote(num_cpus=resources["cpus_per_run"], num_gpus=resources["gpus_per_run"], max_retries=0)(
            execute_run_safely
        )
        started = time.time()
        futures = {remote.remote(run, str(output.resolve())): run for run in pending}
        try:
            waiting = list(futures)
            while waiting:
                done, waiting = ray.wait(waiting, num_returns=1)
                run = futures[done[0]]
                try:
                    result = ray.get(done[0])
                except Exception as error:  # the worker died (killed, out of memory): the run is failed
                    result = {"status": "failed", "task": run.task.name, "method": run.method.name, "seed": run.seed,
                              "error": f"{type(error).__name__}: {error}"}  # fmt: skip
                results[run.key] = result
                outcome = "failed" if result["status"] != "finished" else (
                    f"success {result['final']['success_rate']:.2f}")  # fmt: skip
                print(f"[study {study.name}] {len(results)}/{len(pending)} done ({(time.time() - started) / 60:.1f} "
                      f"min): {run.key} {outcome}", flush=True)  # fmt: skip
        finally:
            if started_ray:
                ray.shutdown()
    for run in runs:
        if run.key not in results:
            results[run.key] = json.loads((run.directory(output) / RESULT_FILE).read_text())
    return [results[run.key] for run in runs]
