"""MLP baselines with DAIR's input normalisation: the scaled flattening extractor and the per-agent SAC+MLP policy."""

from sb3_dair.mlp.extractors import ScaledCombinedExtractor
from sb3_dair.mlp.policies import PerAgentMlpActor, PerAgentMlpCritic, PerAgentMlpPolicy, squashed_gaussian

__all__ = [
    "PerAgentMlpActor",
    "PerAgentMlpCritic",
    "PerAgentMlpPolicy",
    "ScaledCombinedExtractor",
    "squashed_gaussian",
]
