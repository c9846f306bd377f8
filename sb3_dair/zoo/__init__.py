"""RL Baselines3 Zoo integration: the DAIR algorithms in rl_zoo3's ``train`` / ``enjoy`` / ``record_video`` commands.

``python -m sb3_dair.zoo train --algo dair --env BimanualPointRearrange-v0 --gym-packages bimanual_gym
--conf-file zoo_configs/dair_cpu.yml`` is rl_zoo3's own ``train`` after :func:`register_algos`; see ``docs/zoo.md``.
"""

from sb3_dair.tools.config_files import load_entry
from sb3_dair.zoo.config import CONFIG_ALGOS, check_config, zoo_keys
from sb3_dair.zoo.experiment import ZooExperimentManager
from sb3_dair.zoo.registration import ZOO_ALGOS, register_algos

__all__ = [
    "CONFIG_ALGOS",
    "ZOO_ALGOS",
    "ZooExperimentManager",
    "check_config",
    "load_entry",
    "register_algos",
    "zoo_keys",
]
