"""DAIR: entity-attention policies and the multi-agent SAC with the disentangled-attention regulariser."""

from sb3_dair.dair.networks import EntityAttentionNet, dair_penalty
from sb3_dair.dair.policies import DairActor, DairCritic, DairPolicy, EntityExtractor
from sb3_dair.dair.sac import SAC

__all__ = ["SAC", "DairActor", "DairCritic", "DairPolicy", "EntityAttentionNet", "EntityExtractor", "dair_penalty"]
