"""Runs that continue a run of another study (``continues`` in a study file): which settings extend a run, and the
one-off take-over of the source run's checkpoints and stage models."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

from sb3_dair.study.checkpoint import RESULT_FILE, STATE_FILE, atomic_write_json, read_checkpoint, remove_checkpoints
from sb3_dair.study.schema import RunSpec, Study, StudyError
from sb3_dair.study.slim_checkpoint import SLIM_FILE, read_slim_state

#: a run's full checkpoint folder (see :mod:`sb3_dair.study.run`)
CHECKPOINT_FOLDER = "checkpoint"
#: written once the files of the run a run continues are copied into its folder: the source
CONTINUED_FILE = "continued_from.json"


def extension_problems(recorded: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """How ``current`` settings differ from ``recorded`` ones other than by extending the run: a larger budget with
    a longer last curriculum stage, other transfer object counts and another evaluation protocol are an extension
    (the evaluations so far keep theirs); anything else (task, method, training, seed, ...) is listed."""
    problems = [key for key in current if key not in ("task", "evaluation") and recorded.get(key) != current[key]]
    old_task, new_task = recorded.get("task", {}), current["task"]
    loose = ("budget", "curriculum", "transfer_n_objects")
    keys = sorted((set(old_task) | set(new_task)) - set(loose))  # an absent key (no reward_type, ...) differs too
    problems += [f"task.{key}" for key in keys if old_task.get(key) != new_task.get(key)]
    if new_task["budget"] < old_task.get("budget", math.inf):
        problems.append("task.budget (smaller)")
    old_stages, new_stages = old_task.get("curriculum") or [], new_task["curriculum"] or []
    same_length = len(old_stages) == len(new_stages)
    if (
        not same_length
        or old_stages[:-1] != new_stages[:-1]
        or any(
            old["n_objects"] != new["n_objects"] or new["steps"] < old["steps"]
            for old, new in zip(old_stages[-1:], new_stages[-1:], strict=False)
        )
    ):
        problems.append("task.curriculum (only the last stage may grow)")
    return problems


def with_continues_resolved(study: Study, output_dir: str | Path | None) -> Study:
    """``study`` with its relative ``continues`` folders read against the folder its results belong to.

    Like ``output_dir``, a relative ``continues`` folder names a place in the project the study's results are
    written to: without ``output_dir`` (the study's own ``output_dir``), the working directory; with an output folder
    that ends in the study's ``output_dir`` (``--out /elsewhere/results/long``), the part before it
    (``/elsewhere``), so that a study run from a ``git worktree`` into a checkout's results continues that checkout's
    runs, not the worktree's committed, older copies of them.

    :raises StudyError: if a relative ``continues`` folder meets an output folder that does not end in the study's
        ``output_dir`` (the folder it is relative to is then unknown)
    """
    if output_dir is None or not study.continues:
        return study
    output, own = Path(output_dir), Path(study.output_dir)
    ends_in_own = not own.is_absolute() and output.parts[len(output.parts) - len(own.parts) :] == own.parts
    root = Path(*output.parts[: len(output.parts) - len(own.parts)]) if ends_in_own else None
    continues = {}
    for key, folder in study.continues.items():
        if Path(folder).is_absolute():
            continues[key] = folder
        elif root is None:
            raise StudyError(
                f"continues.{key}: {folder!r} is relative to the project of the study's output_dir "
                f"({study.output_dir!r}), and the output folder {str(output)!r} does not end in it: give the folder "
                "as an absolute path, or an output folder ending in output_dir"
            )
        else:
            continues[key] = str(root / folder)
    return dataclasses.replace(study, continues=continues)


def take_over(run: RunSpec, folder: Path, verbose: int) -> None:
    """Copy the checkpoints and stage models of the run ``run`` continues (``continues`` in the study file) into its
    own folder, before it starts: the source study keeps its files, and this run goes on from them.

    Every file is copied under a temporary name and moved into place; :data:`CONTINUED_FILE`, written last, records
    the source and says the copy is complete (a copy cut short is made again on the next call)."""
    source = run.continues_from
    assert source is not None
    state = read_checkpoint(source / CHECKPOINT_FOLDER)
    slim = read_slim_state(source / SLIM_FILE)
    if state is None and slim is None:
        raise FileNotFoundError(
            f"{run.key} continues {source}, which has no checkpoint (checkpoint/ or {SLIM_FILE}); a finished run "
            "keeps them only with keep_checkpoints: true in its study"
        )
    newest = max(int(found["num_timesteps"]) for found in (state, slim) if found is not None)
    if (source / RESULT_FILE).is_file():
        finished = int(json.loads((source / RESULT_FILE).read_text())["num_timesteps"])
        if newest < finished:  # e.g. a worktree's committed resume.ckpt beside a result.json copied in later
            raise ValueError(
                f"{run.key} continues {source}, whose result.json finished at {finished} env steps but whose newest "
                f"checkpoint is at {newest}: these are not the finished run's checkpoints (a stale copy?)"
            )
    remove_checkpoints(folder / CHECKPOINT_FOLDER)  # what an earlier, interrupted copy left
    for path in sorted(source.glob("stage*.zip")):
        copy_file(path, folder / path.name)
    if state is not None:  # only the directory checkpoint.json names, then checkpoint.json itself
        directory = state["directory"]
        (folder / CHECKPOINT_FOLDER).mkdir(parents=True, exist_ok=True)
        shutil.copytree(source / CHECKPOINT_FOLDER / directory, folder / CHECKPOINT_FOLDER / directory)
        copy_file(source / CHECKPOINT_FOLDER / STATE_FILE, folder / CHECKPOINT_FOLDER / STATE_FILE)
    if slim is not None:
        copy_file(source / SLIM_FILE, folder / SLIM_FILE)
    taken = state if state is not None else slim
    assert taken is not None
    record = {
        "folder": str(source),
        "num_timesteps": int(taken["num_timesteps"]),
        "run_settings": taken["run_settings"],
    }
    atomic_write_json(folder / CONTINUED_FILE, record)
    if verbose:
        print(f"[{run.key}] continues {source} (its {'checkpoint' if state is not None else SLIM_FILE})", flush=True)


def copy_file(source: Path, target: Path) -> None:
    temp = target.with_name(f".{target.name}.copy.tmp")
    shutil.copy2(source, temp)
    os.replace(temp, target)


def record_continuation(folder: Path, state: dict[str, Any]) -> None:
    """The take-over record (:data:`CONTINUED_FILE`) into ``state``."""
    state["continued_from"] = json.loads((folder / CONTINUED_FILE).read_text())
