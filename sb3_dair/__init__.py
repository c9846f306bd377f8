"""sb3_dair: DAIR (ICLR 2022) for Stable-Baselines3: entity-attention SAC with disentangled-attention regularisation."""

from sb3_dair.dair import (
    CPU_ENV_ID,
    CPU_N_ENVS,
    SAC,
    DairPolicy,
    EntityAttentionNet,
    cpu_env_kwargs,
    cpu_preset,
    dair_penalty,
    paper_preset,
    transfer,
)
from sb3_dair.maddpg import MADDPG
from sb3_dair.mlp import PerAgentMlpPolicy, ScaledCombinedExtractor

__all__ = [
    "CPU_ENV_ID",
    "CPU_N_ENVS",
    "MADDPG",
    "SAC",
    "DairPolicy",
    "EntityAttentionNet",
    "PerAgentMlpPolicy",
    "ScaledCombinedExtractor",
    "cpu_env_kwargs",
    "cpu_preset",
    "dair_penalty",
    "paper_preset",
    "transfer",
]
