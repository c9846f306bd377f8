"""Input normalisation for the MLP baselines: the same fixed ``input_scale`` as DAIR's entity extractor."""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import CombinedExtractor

from sb3_dair.common.utils import check_input_scale


class ScaledCombinedExtractor(CombinedExtractor):
    """SB3's :class:`~stable_baselines3.common.torch_layers.CombinedExtractor` (every Dict entry flattened and
    concatenated) with the result multiplied by ``input_scale``.

    This gives the MLP baselines (stock SAC ``MultiInputPolicy``, MADDPG, the per-agent SAC+MLP) the inputs that
    :class:`sb3_dair.dair.policies.EntityExtractor` gives the attention networks: every observation entry, goals
    included, times the same factor. The scaling happens inside the network, so the env's goals stay metric and
    HER's ``compute_reward`` is unaffected.

    :param observation_space: a Dict observation space of Box entries
    :param input_scale: factor applied to every input (``sb3_dair.dair.presets.INPUT_SCALE`` = 10 in the presets)
    """

    def __init__(self, observation_space: spaces.Dict, input_scale: float = 1.0) -> None:
        super().__init__(observation_space)
        self.input_scale = check_input_scale(input_scale)

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:  # type: ignore[override]
        features = super().forward(observations)
        return features if self.input_scale == 1.0 else features * self.input_scale
