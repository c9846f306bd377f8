"""The per-agent squashed Gaussian of SAC, shared by the DAIR and the per-agent MLP actors."""

from __future__ import annotations

import math

import torch as th
from torch.nn import functional as F

# Same bounds as stable_baselines3.sac.policies
LOG_STD_MIN, LOG_STD_MAX = -20, 2
LOG_2, HALF_LOG_2PI = math.log(2.0), 0.5 * math.log(2 * math.pi)


def agent_major_noise(n_agents: int, batch_size: int, action_dim: int, device: th.device | str) -> th.Tensor:
    """Standard normal noise ``(B, N, a)`` for :func:`squashed_gaussian`.

    Filled in place into an agent-major layout, exactly as ``randn_like`` filled the actor's strided mean in earlier
    versions, so that fixed-seed runs give the same random stream.
    """
    return th.empty(n_agents, batch_size, action_dim, device=device).transpose(0, 1).normal_()


def squashed_gaussian(mean: th.Tensor, log_std: th.Tensor, noise: th.Tensor | None) -> tuple[th.Tensor, th.Tensor]:
    """Reparametrised sample ``tanh(mean + noise * std)`` and its log-density summed over the last dimension.

    :param mean: ``(..., a)``
    :param log_std: ``(..., a)``, clamped to SB3's bounds
    :param noise: standard normal noise of the shape of ``mean`` (``None``: the mean action)
    :return: actions ``(..., a)`` in ``[-1, 1]`` and log-probabilities ``(...)``
    """
    log_std = th.clamp(log_std, LOG_STD_MIN, LOG_STD_MAX)
    if noise is None:
        noise = th.zeros_like(mean)
        pre_tanh = mean
    else:
        pre_tanh = mean + noise * log_std.exp()
    # Gaussian log-density ((pre_tanh - mean) / std is the noise) minus log|d tanh(u)/du| = 2 (log 2 - u -
    # softplus(-2u)) (numerically stable form)
    gaussian = -0.5 * noise.square() - log_std - HALF_LOG_2PI
    log_det = 2.0 * (LOG_2 - pre_tanh - F.softplus(-2.0 * pre_tanh))
    return th.tanh(pre_tanh), (gaussian - log_det).sum(-1)
