"""Writing files so that a kill at any moment leaves either the old or the new file, never a torn one.

Each writer writes a temporary file in the same folder, flushes it to disk and renames it over the target
(``os.replace`` is atomic on POSIX and Windows). :func:`save_checkpoint` writes a model's checkpoint set (model zip,
replay buffer, VecNormalize statistics) this way, model last: a checkpoint whose zip exists is complete.
"""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import CSVOutputFormat, KVWriter, Logger, make_output_format


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed over ``path`` when the block ends without error (and
    removed otherwise). The temporary name keeps the suffix (SB3 appends ``.zip`` to names without it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(handle)
    temporary_path = Path(temporary)
    try:
        yield temporary_path
        with open(temporary_path, "rb") as file:
            os.fsync(file.fileno())
        os.replace(temporary_path, path)
    finally:
        temporary_path.unlink(missing_ok=True)


def remove_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporary files that writers killed before their rename left in ``folder``; returns them."""
    stale = [path for path in Path(folder).glob(".*.tmp*") if path.is_file()]
    for path in stale:
        path.unlink()
    return stale


def atomic_write(path: str | os.PathLike, write: Callable[[Path], Any]) -> Path:
    """Call ``write(temporary_path)`` and rename the result over ``path``."""
    with atomic_path(path) as temporary:
        write(temporary)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return atomic_write(path, lambda temporary: temporary.write_text(text))


def save_model(model: BaseAlgorithm, path: str | os.PathLike) -> Path:
    """``model.save`` to ``path`` (``.zip`` added when missing), atomically."""
    path = Path(path)
    path = path if path.suffix == ".zip" else path.with_name(path.name + ".zip")
    return atomic_write(path, model.save)


def save_checkpoint(
    model: BaseAlgorithm,
    folder: str | os.PathLike,
    name_prefix: str = "rl_model",
    replay_buffer: bool = False,
    vecnormalize: bool = True,
) -> Path:
    """Write a checkpoint with SB3's ``CheckpointCallback`` names, every file atomically, the model zip last:
    ``<prefix>_replay_buffer_<N>_steps.pkl``, ``<prefix>_vecnormalize_<N>_steps.pkl``, ``<prefix>_<N>_steps.zip``.

    :param replay_buffer: also save the replay buffer (off-policy algorithms)
    :param vecnormalize: also save the ``VecNormalize`` statistics when the model's env has them
    :return: the model zip
    """
    folder, steps = Path(folder), model.num_timesteps
    if replay_buffer and getattr(model, "replay_buffer", None) is not None:
        atomic_write(folder / f"{name_prefix}_replay_buffer_{steps}_steps.pkl", model.save_replay_buffer)  # type: ignore[attr-defined]
    if vecnormalize and (statistics := model.get_vec_normalize_env()) is not None:
        atomic_write(folder / f"{name_prefix}_vecnormalize_{steps}_steps.pkl", statistics.save)
    return save_model(model, folder / f"{name_prefix}_{steps}_steps.zip")


def truncate_progress(path: str | os.PathLike, steps: int, key: str = "time/total_timesteps") -> int:
    """Drop the rows of an SB3 ``progress.csv`` logged after ``steps`` samples (and a torn last line), so that a run
    resumed from its checkpoint at ``steps`` logs them again once; returns the number of rows kept."""
    path = Path(path)
    if not path.is_file() or path.stat().st_size == 0:
        return 0
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # a row cut by a kill
    lines = text.splitlines(keepends=True)
    if len(lines) <= 1:
        return 0
    header = next(csv.reader([lines[0]]))
    if key not in header:
        return len(lines) - 1
    column = header.index(key)

    def logged_after(line: str) -> bool:
        values = next(csv.reader([line]))
        return column < len(values) and values[column] != "" and float(values[column]) > steps

    kept = [line for line in lines[1:] if not logged_after(line)]
    atomic_write_text(path, lines[0] + "".join(kept))
    return len(kept)


def truncate_monitor(path: str | os.PathLike, env_steps: int) -> int:
    """Drop the episodes of a ``monitor.csv`` that ended after the env's first ``env_steps`` steps (and a torn last
    line), so that a run resumed from a checkpoint taken then keeps exactly the episodes it remembers."""
    path = Path(path)
    if not path.is_file():
        return 0
    lines = path.read_text().splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    if len(lines) < 2:
        return 0
    head, header, rows = lines[0], lines[1], lines[2:]
    columns = next(csv.reader([header]))
    if not head.startswith("#") or "l" not in columns:
        raise ValueError(f"{path} is not a Monitor file (no '#' line and header with 'l')")
    length = columns.index("l")
    kept, total = [], 0
    for row in rows:
        total += int(row.split(",")[length])
        if total > env_steps:
            break
        kept.append(row)
    atomic_write_text(path, head + header + "".join(kept))
    return len(kept)


class AppendingCSVOutputFormat(CSVOutputFormat):
    """SB3's CSV log format continuing an existing ``progress.csv`` (SB3's own truncates it): the header already
    written is kept and new rows follow the old ones."""

    def __init__(self, filename: str):
        path = Path(filename)
        if not path.is_file() or path.stat().st_size == 0:
            super().__init__(filename)
            return
        self.file = open(filename, "r+")  # noqa: SIM115  (not "a": SB3 rewrites the header in place)
        self.keys = next(csv.reader([self.file.readline()]))
        self.file.seek(0, os.SEEK_END)
        self.separator, self.quotechar = ",", '"'


def resumable_logger(folder: str | os.PathLike, stdout: bool = True) -> Logger:
    """An SB3 logger writing ``folder/progress.csv`` (continued when it exists) and, with ``stdout``, the terminal."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    formats: list[KVWriter] = [AppendingCSVOutputFormat(str(Path(folder) / "progress.csv"))]
    if stdout:
        formats.insert(0, make_output_format("stdout", str(folder)))
    return Logger(str(folder), formats)
