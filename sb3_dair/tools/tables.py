"""The one table writer of the command-line programs (pandas): plain text for the terminal, Markdown, CSV, JSON.

Files are written atomically (:func:`sb3_dair.tools.files.atomic_write_text`): a table that is rewritten as its cells
finish is never seen half-written.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from sb3_dair.tools.files import atomic_write_text

#: the file types :func:`write_table` writes
TABLE_SUFFIXES = (".csv", ".md", ".json")


def frame(rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None) -> pd.DataFrame:
    """The rows as a DataFrame (columns in first-seen order, or ``columns``)."""
    columns = list(columns) if columns is not None else list(dict.fromkeys(key for row in rows for key in row))
    return pd.DataFrame(list(rows), columns=columns)


def to_text(table: pd.DataFrame) -> str:
    """A plain-text table for the terminal (left-aligned, no index)."""
    return table.to_string(index=False, justify="left", na_rep="-")


def to_markdown(table: pd.DataFrame, index: bool = False) -> str:
    """A GitHub Markdown (pipe) table."""
    return table.to_markdown(index=index, tablefmt="pipe", missingval="n/a") + "\n"


def json_safe(value: Any) -> Any:
    """``value`` with NaN / inf floats as ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_table(table: pd.DataFrame, path: str | os.PathLike, index: bool = False) -> Path:
    """Write ``table`` as ``.csv``, ``.md`` or ``.json`` (records), chosen by the suffix of ``path``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise ValueError(f"table files end with one of {TABLE_SUFFIXES}, got {path.name!r}")
    if suffix == ".csv":
        text = table.to_csv(index=index)
    elif suffix == ".md":
        text = to_markdown(table, index=index)
    else:
        text = json.dumps(json_safe(table.to_dict(orient="records")), indent=2) + "\n"
    atomic_write_text(path, text)
    return path
