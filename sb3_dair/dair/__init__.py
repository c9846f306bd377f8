"""DAIR: entity-attention policies and the multi-agent SAC with the disentangled-attention regulariser."""

from sb3_dair.dair.networks import EntityAttentionNet, dair_penalty
from sb3_dair.dair.policies import DairActor, DairCritic, DairPolicy, EntityExtractor
from sb3_dair.dair.presets import CPU_ENV_ID, CPU_N_ENVS, cpu_env_kwargs, cpu_preset, paper_preset
from sb3_dair.dair.sac import SAC
from sb3_dair.dair.transfer import check_transferable, transfer

__all__ = [
    "CPU_ENV_ID",
    "CPU_N_ENVS",
    "SAC",
    "DairActor",
    "DairCritic",
    "DairPolicy",
    "EntityAttentionNet",
    "EntityExtractor",
    "check_transferable",
    "cpu_env_kwargs",
    "cpu_preset",
    "dair_penalty",
    "paper_preset",
    "transfer",
]
