"""sb3_dair: DAIR (ICLR 2022) for Stable-Baselines3: entity-attention SAC with disentangled-attention regularisation."""

from sb3_dair.dair import (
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

__all__ = [
    "MADDPG",
    "SAC",
    "DairPolicy",
    "EntityAttentionNet",
    "cpu_env_kwargs",
    "cpu_preset",
    "dair_penalty",
    "paper_preset",
    "transfer",
]
