"""bimanual_gym: two-robot goal-conditioned MuJoCo manipulation tasks from the DAIR paper (ICLR 2022).

Importing the package registers every task ID listed in :data:`ENV_IDS` with Gymnasium.
"""

import os
import sys

# Headless Linux machines have no display for OpenGL; EGL renders offscreen there. Must precede importing mujoco.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from bimanual_gym.diagnostics import route_mujoco_warnings
from bimanual_gym.env import BimanualEnv
from bimanual_gym.layout import OBSERVATION_KEYS, EntityLayout
from bimanual_gym.registration import ENV_IDS, register_envs

register_envs()
route_mujoco_warnings()  # not into MUJOCO_LOG.TXT in the working directory

__all__ = ["ENV_IDS", "OBSERVATION_KEYS", "BimanualEnv", "EntityLayout"]
