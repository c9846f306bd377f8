"""MADDPG with MLP networks (Lowe et al., 2017): the multi-agent baseline of the DAIR paper."""

from sb3_dair.maddpg.maddpg import MADDPG
from sb3_dair.maddpg.policies import MADDPGPolicy, MlpPolicy, MultiInputPolicy

__all__ = ["MADDPG", "MADDPGPolicy", "MlpPolicy", "MultiInputPolicy"]
