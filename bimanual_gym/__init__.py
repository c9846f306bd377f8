"""bimanual_gym: multi-robot goal-conditioned MuJoCo manipulation tasks from the DAIR paper (ICLR 2022).

Importing the package registers every task ID listed in :data:`ENV_IDS` with Gymnasium through entry-point strings:
neither this import nor :mod:`bimanual_gym.layout` (the observation contract the policies read) loads MuJoCo, which
is imported when the first env is made.
"""

import os
import sys
from typing import Any

# Headless Linux machines have no display for OpenGL; EGL renders offscreen there. Must precede importing mujoco,
# which every env module does after this package's __init__ has run.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from bimanual_gym.layout import OBSERVATION_KEYS, EntityLayout
from bimanual_gym.registration import ENV_IDS, register_envs

register_envs()

__all__ = ["ENV_IDS", "OBSERVATION_KEYS", "BimanualEnv", "EntityLayout", "parallel_env"]


def parallel_env(env_id: str, **kwargs: Any):
    """A PettingZoo ``ParallelEnv`` view of a registered task, one agent per robot (see :mod:`bimanual_gym.marl`).

    :param env_id: a registered ID (see :data:`ENV_IDS`)
    :param kwargs: passed to ``gym.make`` (``max_episode_steps``, ``n_objects``, ...)
    """
    from bimanual_gym.marl import parallel_env as make_parallel_env

    return make_parallel_env(env_id, **kwargs)


def __getattr__(name: str) -> Any:
    if name == "BimanualEnv":  # imports MuJoCo, so only on first use
        from bimanual_gym.env import BimanualEnv

        return BimanualEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
