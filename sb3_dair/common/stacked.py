"""Stacked per-agent layers: ``S`` independent linear layers (one per agent, critic copy or head) applied in one
batched matmul, so that no Python loop runs over agents or critics.

Agent (or head) ``s`` owns index ``s`` of every parameter tensor: ``weight`` is ``(S, in, out)`` and ``bias``
``(S, 1, out)``. Each stack is initialised like :class:`torch.nn.Linear`.
"""

from __future__ import annotations

import math

import torch as th
from torch import nn


class StackedLinear(nn.Module):
    """``S`` independent linear layers applied in one ``baddbmm``.

    Maps ``(S, L, in)`` (one input per stack) or ``(L, in)`` (the same input for every stack) to ``(S, L, out)``.

    :param n_stack: number of independent layers ``S``
    :param in_features: input width
    :param out_features: output width
    :param bias: whether the layers have a bias
    """

    def __init__(self, n_stack: int, in_features: int, out_features: int, bias: bool = True) -> None:
        super().__init__()
        self.n_stack, self.in_features, self.out_features = n_stack, in_features, out_features
        self.weight = nn.Parameter(th.empty(n_stack, in_features, out_features))
        self.bias = nn.Parameter(th.empty(n_stack, 1, out_features)) if bias else None
        self.reset_parameters()

    def reset_parameters(self) -> None:
        # Same distribution as torch.nn.Linear's default initialisation.
        bound = 1.0 / math.sqrt(self.in_features)
        nn.init.uniform_(self.weight, -bound, bound)
        if self.bias is not None:
            nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: th.Tensor) -> th.Tensor:
        if x.dim() == 2:
            x = x.expand(self.n_stack, *x.shape)
        if self.bias is None:
            return th.bmm(x, self.weight)
        return th.baddbmm(self.bias, x, self.weight)

    def extra_repr(self) -> str:
        return f"n_stack={self.n_stack}, in_features={self.in_features}, out_features={self.out_features}"


class StackedMLP(nn.Module):
    """``S`` independent 2-layer MLPs ``in -> hidden -> out`` (activation after the first layer, optionally the last).

    :param n_stack: number of independent MLPs
    :param in_features: input width
    :param hidden: hidden width
    :param out_features: output width
    :param activation_fn: activation class
    :param last_activation: apply the activation after the output layer too
    """

    def __init__(
        self,
        n_stack: int,
        in_features: int,
        hidden: int,
        out_features: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        last_activation: bool = False,
    ) -> None:
        super().__init__()
        self.fc1 = StackedLinear(n_stack, in_features, hidden)
        self.fc2 = StackedLinear(n_stack, hidden, out_features)
        self.act = activation_fn()
        self.last_activation = last_activation

    def forward(self, x: th.Tensor) -> th.Tensor:
        x = self.fc2(self.act(self.fc1(x)))
        return self.act(x) if self.last_activation else x


def create_stacked_mlp(
    n_stack: int,
    input_dim: int,
    output_dim: int,
    net_arch: list[int],
    activation_fn: type[nn.Module] = nn.ReLU,
    squash_output: bool = False,
) -> nn.Sequential:
    """The stacked counterpart of SB3's ``create_mlp``: ``n_stack`` MLPs with the same architecture.

    :param n_stack: number of independent MLPs (one per agent)
    :param input_dim: input width
    :param output_dim: output width
    :param net_arch: hidden layer widths
    :param activation_fn: activation class, after every hidden layer
    :param squash_output: end with ``tanh``
    :return: an ``nn.Sequential`` mapping ``(L, in)`` or ``(S, L, in)`` to ``(S, L, out)``
    """
    layers: list[nn.Module] = []
    last_dim = input_dim
    for width in net_arch:
        layers += [StackedLinear(n_stack, last_dim, width), activation_fn()]
        last_dim = width
    layers.append(StackedLinear(n_stack, last_dim, output_dim))
    if squash_output:
        layers.append(nn.Tanh())
    return nn.Sequential(*layers)
