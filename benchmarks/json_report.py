"""The one way every benchmark here reports: indented JSON on stdout and, with ``--output``, the same text in a file.

Every report carries the machine and library versions it was measured with (``sb3_dair.common.provenance``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sb3_dair.common.provenance import system_info


def print_and_write(report: dict[str, Any], output: str | Path | None) -> None:
    """Print ``report`` plus a ``"system"`` entry as indented JSON and, if ``output`` is given, write it there."""
    text = json.dumps({**report, "system": system_info()}, indent=2)
    print(text)
    if output is not None:
        Path(output).write_text(text + "\n")
