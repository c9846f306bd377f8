"""Health signals of a running simulation, for benchmarks and long runs."""

from __future__ import annotations

import mujoco


def warning_counts(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warning counters of ``data`` that are non-zero, by warning name (``mjWARN_...``).

    MuJoCo clears the counters on ``mj_resetData`` (every env reset), so read them before resetting to accumulate.
    """
    counts = {}
    for name, kind in mujoco.mjtWarning.__members__.items():
        if kind != mujoco.mjtWarning.mjNWARNING and data.warning[int(kind)].number:
            counts[name] = int(data.warning[int(kind)].number)
    return counts
