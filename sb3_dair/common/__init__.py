"""Building blocks shared by the multi-agent algorithms of sb3_dair (DAIR, MADDPG)."""

from sb3_dair.common.agents import agent_action_dim
from sb3_dair.common.stacked import StackedLinear, StackedMLP, create_stacked_mlp
from sb3_dair.common.utils import frozen

__all__ = ["StackedLinear", "StackedMLP", "agent_action_dim", "create_stacked_mlp", "frozen"]
