"""Entity-attention networks of DAIR (paper section 4.1, equations 4-5), batched over agents and twin critics.

Notation: ``N`` agents (robots), ``M`` interaction regions, ``E = N + M`` entities, ``K`` stacked copies of the whole
network (``K = 1`` for the actor, ``K = n_critics`` for the twin critics), ``S = K * N`` *heads*, one per (copy, agent).
Every head ``(k, i)`` owns its own parameters, stored as stacked weights ``(S, in, out)`` and applied with one
``torch.baddbmm`` call per layer, so no Python loop runs over agents or critics.

For head ``i`` (the copy index is dropped):

* ``f_ii`` (``own`` encoder) encodes ``s_i`` (the critic: ``concat(s_i, a_i)``),
* ``f_ij, j <= N, j != i`` (``other`` encoder, shared by the other agents) encodes ``s_j``,
* ``f_ij, j > N`` (``region`` encoder, shared by the regions) encodes the region token
  ``concat(achieved_goal[m], regions[m], desired_goal[m])``,
* ``beta_ij = f_ii(s_i)^T W_q^T W_k f_ij(s_j) / sqrt(d_q)``, ``alpha_i = softmax_j(beta_i)`` over all ``E`` entities
  (including ``i`` itself), ``v_i = sum_j alpha_ij f_ij(s_j)``,
* output ``h_i(f_ii(s_i) + LayerNorm(g_i(v_i)))`` with ``g_i`` one linear layer and ``h_i`` a 2-layer MLP.

Choices the paper leaves open (also listed in ``docs/dair.md``):

* encoders are ``Linear -> act -> Linear -> act`` (activation after both layers); ``h_i`` is
  ``Linear -> act -> Linear``;
* ``W_q`` has a bias, ``W_k`` has none (a key bias adds the same constant to every ``beta_ij`` of a row and cancels
  in the softmax), and ``beta`` is computed as ``f_ij . (W_k^T q_i)`` so the keys of the entities are never built;
* ``LayerNorm`` has a per-head affine transform;
* with ``share_encoders=True`` the three encoders and ``W_q``/``W_k`` are shared by all agents (one set per critic
  copy); ``g_i`` and ``h_i`` are never shared;
* the critic's ``other`` encoder sees the other agents' states only, not their actions (the paper's ``Q_i(s, a_i)``).

The action-independent encodings (other agents, regions) are computed once per forward call for all heads in
batched ops (``encode_context``), separately from the action-dependent own encoding; they are not cached across calls
because SB3's update order changes the critic's weights between its two calls on the same observations.
"""

from __future__ import annotations

import math

import torch as th
from torch import nn
from torch.nn import functional as F


class StackedLinear(nn.Module):
    """``S`` independent linear layers applied in one ``baddbmm``: ``(S, L, in) -> (S, L, out)``.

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


def _others_index(n_agents: int) -> th.Tensor:
    """``(N, N - 1)`` table: row ``i`` lists the other agents ``j != i`` in increasing order."""
    return th.tensor([[j for j in range(n_agents) if j != i] for i in range(n_agents)], dtype=th.long)


def _to_global_index(n_agents: int, n_regions: int) -> th.Tensor:
    """``(N, E)`` table: global entity ``j`` -> its column in head ``i``'s internal order ``[i, others, regions]``.

    Internally head ``i`` orders its entities as itself, the other agents, then the regions; the attention returned to
    users (and used by the DAIR term, which compares rows of different agents) is in the global order ``1..N+M``.
    """
    index = th.empty(n_agents, n_agents + n_regions, dtype=th.long)
    for i in range(n_agents):
        internal = [i] + [j for j in range(n_agents) if j != i] + list(range(n_agents, n_agents + n_regions))
        for column, entity in enumerate(internal):
            index[i, entity] = column
    return index


class EntityAttentionNet(nn.Module):
    """``K`` copies of the per-agent entity-attention network of DAIR, all agents and copies batched.

    :param n_agents: number of agents ``N``
    :param robot_dim: width of one robot entity ``s_i``
    :param region_dim: width of one region token (position, region state and goal)
    :param out_dim: output width of ``h_i`` per agent (``2 * dim(a_i)`` for the actor, ``1`` for a critic)
    :param own_extra_dim: extra input of the own encoder (``dim(a_i)`` for the critic, ``0`` for the actor)
    :param n_copies: number of stacked independent copies ``K`` (the twin critics)
    :param embed_dim: width of the entity encodings ``f_ij`` (paper: 512)
    :param attention_dim: width ``d_q`` of queries and keys (default: ``embed_dim``)
    :param head_dim: hidden width of ``h_i`` (default: ``embed_dim``)
    :param share_encoders: share the entity encoders and ``W_q``/``W_k`` across agents (``g_i``, ``h_i`` stay per agent)
    :param activation_fn: activation class
    """

    def __init__(
        self,
        n_agents: int,
        robot_dim: int,
        region_dim: int,
        out_dim: int,
        own_extra_dim: int = 0,
        n_copies: int = 1,
        embed_dim: int = 512,
        attention_dim: int | None = None,
        head_dim: int | None = None,
        share_encoders: bool = False,
        activation_fn: type[nn.Module] = nn.ReLU,
    ) -> None:
        super().__init__()
        self.n_agents, self.n_copies, self.share_encoders = n_agents, n_copies, share_encoders
        self.embed_dim = embed_dim
        self.attention_dim = attention_dim or embed_dim
        head_dim = head_dim or embed_dim
        n_heads = n_copies * n_agents
        n_enc = n_copies if share_encoders else n_heads

        def encoder(in_features: int) -> StackedMLP:
            return StackedMLP(n_enc, in_features, embed_dim, embed_dim, activation_fn, last_activation=True)

        self.own_encoder = encoder(robot_dim + own_extra_dim)
        self.other_encoder = encoder(robot_dim) if n_agents > 1 else None
        self.region_encoder = encoder(region_dim)
        self.w_q = StackedLinear(n_enc, embed_dim, self.attention_dim, bias=True)
        self.w_k = StackedLinear(n_enc, embed_dim, self.attention_dim, bias=False)
        self.g = StackedLinear(n_heads, embed_dim, embed_dim)
        self.norm_weight = nn.Parameter(th.ones(n_heads, 1, embed_dim))
        self.norm_bias = nn.Parameter(th.zeros(n_heads, 1, embed_dim))
        self.h = StackedMLP(n_heads, embed_dim, head_dim, out_dim, activation_fn)
        self.register_buffer("others_index", _others_index(n_agents), persistent=False)
        self._global_index_cache: dict[int, th.Tensor] = {}

    # -- helpers -----------------------------------------------------------------------------------------------------
    def _encode(self, mlp: StackedMLP | StackedLinear, x: th.Tensor) -> th.Tensor:
        """Apply a per-head (or shared) stacked module to ``x`` of shape ``(K, N, L, in)`` -> ``(K * N, L, out)``."""
        k, n, length, width = x.shape
        if self.share_encoders:
            return mlp(x.reshape(k, n * length, width)).reshape(k * n, length, -1)
        return mlp(x.reshape(k * n, length, width))

    def global_index(self, n_regions: int, device: th.device) -> th.Tensor:
        key = n_regions
        if key not in self._global_index_cache or self._global_index_cache[key].device != device:
            self._global_index_cache[key] = _to_global_index(self.n_agents, n_regions).to(device)
        return self._global_index_cache[key]

    def encode_context(self, robots: th.Tensor, regions: th.Tensor) -> th.Tensor:
        """Action-independent encodings: other agents and regions, ``(S, B, N - 1 + M, embed_dim)``.

        :param robots: ``(B, N, robot_dim)``
        :param regions: region tokens ``(B, M, region_dim)``
        """
        batch, n_agents, _ = robots.shape
        k, n_regions = self.n_copies, regions.shape[1]
        parts = []
        if self.other_encoder is not None:
            others = robots[:, self.others_index]  # (B, N, N - 1, robot_dim)
            others = others.transpose(0, 1).reshape(1, n_agents, batch * (n_agents - 1), -1).expand(k, -1, -1, -1)
            parts.append(self._encode(self.other_encoder, others).reshape(k * n_agents, batch, n_agents - 1, -1))
        flat_regions = regions.reshape(1, 1, batch * n_regions, -1)
        if self.share_encoders:
            enc = self.region_encoder(flat_regions.reshape(1, batch * n_regions, -1).expand(k, -1, -1))
            enc = enc.reshape(k, 1, batch, n_regions, -1).expand(-1, n_agents, -1, -1, -1)
            parts.append(enc.reshape(k * n_agents, batch, n_regions, -1))
        else:
            enc = self.region_encoder(flat_regions.reshape(1, batch * n_regions, -1).expand(k * n_agents, -1, -1))
            parts.append(enc.reshape(k * n_agents, batch, n_regions, -1))
        return th.cat(parts, dim=2)

    def forward(
        self, robots: th.Tensor, regions: th.Tensor, own_extra: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """Run all heads.

        :param robots: ``(B, N, robot_dim)``
        :param regions: region tokens ``(B, M, region_dim)``
        :param own_extra: extra own-encoder input ``(B, N, own_extra_dim)`` (the critic's per-agent actions)
        :return: outputs ``(K, B, N, out_dim)`` and attention ``(K, B, N, N + M)`` in global entity order
        """
        batch, n_agents, _ = robots.shape
        k = self.n_copies
        own_in = robots if own_extra is None else th.cat([robots, own_extra], dim=-1)
        own_in = own_in.transpose(0, 1).unsqueeze(0).expand(k, -1, -1, -1)  # (K, N, B, in)
        own = self._encode(self.own_encoder, own_in)  # (S, B, d)
        context = self.encode_context(robots, regions)  # (S, B, N - 1 + M, d)
        tokens = th.cat([own.unsqueeze(2), context], dim=2)  # (S, B, E, d), internal order [self, others, regions]

        query = self._encode(self.w_q, own.reshape(k, n_agents, batch, -1))  # (S, B, d_q)
        # beta_ij = q_i . (W_k f_ij) = f_ij . (W_k^T q_i): project the query back instead of every key.
        w_k = self.w_k.weight.repeat_interleave(n_agents, dim=0) if self.share_encoders else self.w_k.weight
        query_back = th.bmm(query, w_k.transpose(1, 2))  # (S, B, d)
        # Batched mat-vec products as broadcast multiply + sum: much faster than matmul with tiny matrices on CPU.
        beta = (tokens * query_back.unsqueeze(2)).sum(-1) / math.sqrt(self.attention_dim)  # (S, B, E)
        attn = th.softmax(beta, dim=-1)
        v = (attn.unsqueeze(-1) * tokens).sum(2)  # (S, B, d)

        g = F.layer_norm(self.g(v), (self.embed_dim,)) * self.norm_weight + self.norm_bias
        out = self.h(own + g)  # (S, B, out)
        out = out.reshape(k, n_agents, batch, -1).transpose(1, 2)  # (K, B, N, out)

        n_entities = tokens.shape[2]
        attn = attn.reshape(k, n_agents, batch, n_entities).transpose(1, 2)  # (K, B, N, E) internal order
        index = self.global_index(n_entities - n_agents, attn.device).expand(k, batch, -1, -1)
        return out, th.gather(attn, -1, index)


def dair_penalty(attention: th.Tensor, detach_others: bool = True) -> th.Tensor:
    """DAIR regulariser (paper eq. 6) per agent: ``L_i = sum_{j != i} <alpha_i, alpha_j>^2``.

    :param attention: attention probabilities ``(..., N, N + M)`` in global entity order
    :param detach_others: stop the gradient through ``alpha_j`` in agent ``i``'s term, so that summing the per-agent
        losses gives every agent exactly the gradient of its own objective ``L_attn(phi_i)`` (agent ``i`` does not
        optimise the other agents' attention). The value is the same either way.
    :return: ``(..., N)``
    """
    others = attention.detach() if detach_others else attention
    gram = th.matmul(attention, others.transpose(-1, -2))  # (..., N, N): <alpha_i, alpha_j>
    n = attention.shape[-2]
    off_diagonal = 1.0 - th.eye(n, dtype=attention.dtype, device=attention.device)
    return (gram.square() * off_diagonal).sum(-1)
