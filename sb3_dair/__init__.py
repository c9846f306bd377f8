"""sb3_dair: DAIR (ICLR 2022) for Stable-Baselines3: entity-attention SAC with disentangled-attention regularisation."""

from sb3_dair.dair import SAC, DairPolicy, EntityAttentionNet, dair_penalty

__all__ = ["SAC", "DairPolicy", "EntityAttentionNet", "dair_penalty"]
