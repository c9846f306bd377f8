"""Health signals of a running simulation, for benchmarks and long runs."""

from __future__ import annotations

import logging
import os
import time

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


#: environment variable naming a file that receives MuJoCo's warnings (appended, one line each)
LOG_ENV_VAR = "BIMANUAL_GYM_MUJOCO_LOG"
logger = logging.getLogger("bimanual_gym.mujoco")


def route_mujoco_warnings() -> bool:
    """Send MuJoCo's warnings to the ``bimanual_gym.mujoco`` logger (and to the file named by
    ``$BIMANUAL_GYM_MUJOCO_LOG``, if set) instead of a ``MUJOCO_LOG.TXT`` in the working directory.

    MuJoCo writes that file wherever the process runs whenever it warns (e.g. an unstable simulation), unless a warning
    handler is installed; the handler is process-wide, so one the user installed first is left in place. Returns
    whether ours was installed. The per-kind counters stay readable with :func:`warning_counts`.
    """
    if mujoco.get_mju_user_warning() is not None:
        return False
    mujoco.set_mju_user_warning(_log_warning)
    return True


def _log_warning(message: str) -> None:
    logger.warning("MuJoCo: %s", message)
    path = os.environ.get(LOG_ENV_VAR)
    if path:
        with open(path, "a", encoding="utf-8") as log:
            log.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} WARNING: {message}\n")
