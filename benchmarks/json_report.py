"""The one way every benchmark here reports: indented JSON on stdout and, with ``--output``, the same text in a file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def print_and_write(report: dict[str, Any], output: str | Path | None) -> None:
    """Print ``report`` as indented JSON and, if ``output`` is given, write the same text there."""
    text = json.dumps(report, indent=2)
    print(text)
    if output is not None:
        Path(output).write_text(text + "\n")
