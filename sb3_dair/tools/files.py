"""Writing files so that a kill at any moment leaves either the old or the new file, never a torn one.

Each writer writes a temporary file in the same folder, flushes it to disk and renames it over the target
(``os.replace`` is atomic on POSIX and Windows).
:func:`save_checkpoint` a model's checkpoint set (model zip, replay buffer, VecNormalize statistics), model last: a
checkpoint whose zip exists is complete.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import secrets
import stat
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import CSVOutputFormat, KVWriter, Logger, make_output_format


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed over ``path`` when the block ends without error (and
    removed otherwise). The temporary name keeps the suffix (SB3 appends ``.zip`` to names without it).

    The file gets the permissions a plain ``open(path, "w")`` would give it: those of the file it replaces, or
    0666 less the umask for a new one (``tempfile.mkstemp`` alone would make every result owner-only)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary_path = _create_temporary(path)
    try:
        yield temporary_path
        with open(temporary_path, "rb") as file:
            os.fsync(file.fileno())
        if path.exists():
            os.chmod(temporary_path, stat.S_IMODE(path.stat().st_mode))
        os.replace(temporary_path, path)
    finally:
        temporary_path.unlink(missing_ok=True)


def _create_temporary(path: Path) -> Path:
    """Create an empty, new temporary file beside ``path``; ``os.open``'s mode is masked by the umask."""
    while True:
        temporary = path.with_name(f".{path.stem}.{secrets.token_hex(6)}.tmp{path.suffix}")
        try:
            os.close(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return temporary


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


def _complete_rows(path: Path, header_lines: int) -> int:
    with open(path, "rb") as file:
        return max(file.read().count(b"\n") - header_lines, 0)


#: header lines of the log files a checkpoint records: SB3's ``progress.csv`` and Monitor's ``*.monitor.csv``
LOG_HEADERS = {"progress.csv": 1, "*.monitor.csv": 2}


def log_rows(folder: str | os.PathLike) -> dict[str, int]:
    """The number of complete rows of each log file in ``folder`` (see :data:`LOG_HEADERS`)."""
    folder = Path(folder)
    return {
        path.name: _complete_rows(path, header_lines)
        for pattern, header_lines in LOG_HEADERS.items()
        for path in sorted(folder.glob(pattern))
    }


def truncate_rows(path: str | os.PathLike, rows: int) -> None:
    """Keep the header and the first ``rows`` rows of a log file (see :data:`LOG_HEADERS`), atomically."""
    path = Path(path)
    header_lines = 2 if path.name.endswith("monitor.csv") else 1
    lines = path.read_text().splitlines(keepends=True)
    complete = [line for line in lines if line.endswith("\n")]
    atomic_write_text(path, "".join(complete[: header_lines + rows]))


def save_checkpoint(
    model: BaseAlgorithm,
    folder: str | os.PathLike,
    name_prefix: str = "rl_model",
    replay_buffer: bool = False,
    vecnormalize: bool = True,
    log_folder: str | os.PathLike | None = None,
) -> Path:
    """Write a checkpoint with SB3's ``CheckpointCallback`` names, every file atomically, the model zip last:
    ``<prefix>_replay_buffer_<N>_steps.pkl``, ``<prefix>_vecnormalize_<N>_steps.pkl``, ``<prefix>_logs_<N>_steps.json``
    (the rows the run's log files have now, for a resume to continue them exactly), ``<prefix>_<N>_steps.zip``.

    :param replay_buffer: also save the replay buffer (off-policy algorithms)
    :param vecnormalize: also save the ``VecNormalize`` statistics when the model's env has them
    :param log_folder: the folder of the run's ``progress.csv`` / ``*.monitor.csv`` (``None``: no log record)
    :return: the model zip
    """
    folder, steps = Path(folder), model.num_timesteps
    if replay_buffer and getattr(model, "replay_buffer", None) is not None:
        atomic_write(folder / f"{name_prefix}_replay_buffer_{steps}_steps.pkl", model.save_replay_buffer)  # type: ignore[attr-defined]
    if vecnormalize and (statistics := model.get_vec_normalize_env()) is not None:
        atomic_write(folder / f"{name_prefix}_vecnormalize_{steps}_steps.pkl", statistics.save)
    if log_folder is not None:
        record = json.dumps(log_rows(log_folder), indent=2)
        atomic_write_text(folder / f"{name_prefix}_logs_{steps}_steps.json", record)
    return atomic_write(folder / f"{name_prefix}_{steps}_steps.zip", model.save)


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
