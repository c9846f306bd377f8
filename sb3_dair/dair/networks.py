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
batched ops, separately from the action-dependent own encoding; they are not cached across calls because SB3's
update order changes the critic's weights between its two calls on the same observations. The region tokens, the same
for every head, enter the first region layer once (no per-head copy).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_dair.common.stacked import StackedLinear, StackedMLP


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
    :param compile_attention: run the attention's elementwise part (:func:`attend`) through ``torch.compile`` (fused
        kernels; measured between 14% faster and 15% slower gradient steps at the CPU preset on a shared 2-core
        machine, see docs/performance.md; a one-off compilation of some 20-30 s per input shape; needs a C++ compiler
        on CPU)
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
        compile_attention: bool = False,
    ) -> None:
        super().__init__()
        self.n_agents, self.n_copies, self.share_encoders = n_agents, n_copies, share_encoders
        self.compile_attention = compile_attention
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
        self.logit_scale = 1.0 / math.sqrt(self.attention_dim)

    # -- helpers -----------------------------------------------------------------------------------------------------
    def _per_agent(self, module: StackedMLP | StackedLinear, x: th.Tensor) -> th.Tensor:
        """Apply a per-head (shared: per-copy) stacked module to per-agent inputs ``x`` ``(N, L, in)``, the same for
        every copy, giving ``(K, N, L, out)``."""
        n_agents, length, width = x.shape
        k = self.n_copies
        if self.share_encoders:  # one stack per copy sees the rows of all agents
            return module(x.reshape(n_agents * length, width)).view(k, n_agents, length, -1)
        if k > 1:
            x = x.repeat(k, 1, 1)
        return module(x).view(k, n_agents, length, -1)

    def _per_head(self, module: StackedLinear, x: th.Tensor) -> th.Tensor:
        """Apply a per-head (shared: per-copy) stacked module to ``x`` ``(K, N, L, in)`` -> ``(K, N, L, out)``."""
        k, n_agents, length, width = x.shape
        rows = n_agents * length if self.share_encoders else length
        return module(x.reshape(-1, rows, width)).view(k, n_agents, length, -1)

    def _encode_regions(self, regions: th.Tensor) -> th.Tensor:
        """Region encodings ``(K, N, B, M, d)`` (shared encoders: ``(K, 1, B, M, d)``, broadcast over agents)."""
        batch, n_regions, width = regions.shape
        heads = 1 if self.share_encoders else self.n_agents
        # A 2-D input is the same for every stack: no per-head copy of the region tokens.
        encoded = self.region_encoder(regions.reshape(batch * n_regions, width))
        return encoded.view(self.n_copies, heads, batch, n_regions, -1)

    def _encode_others(self, robots: th.Tensor) -> th.Tensor:
        """Encodings of the other agents ``(K, N, B, N - 1, d)``; row ``i`` lists the agents ``j != i`` in order."""
        batch, n_agents, width = robots.shape
        others = robots[:, self.others_index].transpose(0, 1).reshape(n_agents, batch * (n_agents - 1), width)
        return self._per_agent(self.other_encoder, others).view(self.n_copies, n_agents, batch, n_agents - 1, -1)

    def global_index(self, n_regions: int, device: th.device) -> th.Tensor:
        """``(N, E)`` gather index from head ``i``'s entity order ``[i, others, regions]`` to the global one."""
        if th.compiler.is_compiling():  # a constant of the graph; filling the cache would change the next guard
            return _to_global_index(self.n_agents, n_regions).to(device)
        key = n_regions
        if key not in self._global_index_cache or self._global_index_cache[key].device != device:
            self._global_index_cache[key] = _to_global_index(self.n_agents, n_regions).to(device)
        return self._global_index_cache[key]

    def forward(
        self, robots: th.Tensor, regions: th.Tensor, own_extra: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """Run all heads.

        The entity groups (own, other agents, regions) stay separate tensors: the attention logits and the weighted
        sum are computed group by group, so the ``(S, B, E, d)`` token tensor is never assembled (on a CPU these
        copies cost as much as the matmuls).

        :param robots: ``(B, N, robot_dim)``
        :param regions: region tokens ``(B, M, region_dim)``
        :param own_extra: extra own-encoder input ``(B, N, own_extra_dim)`` (the critic's per-agent actions)
        :return: outputs ``(K, B, N, out_dim)`` and attention ``(K, B, N, N + M)`` in global entity order
        """
        batch, n_agents, _ = robots.shape
        k, n_heads = self.n_copies, self.n_copies * n_agents
        own_in = robots if own_extra is None else th.cat([robots, own_extra], dim=-1)
        own = self._per_agent(self.own_encoder, own_in.transpose(0, 1))  # (K, N, B, d)
        encoded_regions = self._encode_regions(regions)  # (K, N or 1, B, M, d)

        query = self._per_head(self.w_q, own)  # (K, N, B, d_q)
        # beta_ij = q_i . (W_k f_ij) = f_ij . (W_k^T q_i): project the query back instead of every key.
        n_enc = self.w_k.n_stack
        query_back = th.bmm(query.reshape(n_enc, -1, self.attention_dim), self.w_k.weight.transpose(1, 2))
        query_back = query_back.view(k, n_agents, batch, self.embed_dim)
        others = self._encode_others(robots) if self.other_encoder is not None else None  # (K, N, B, N - 1, d)
        # Small batches (rollouts) stay eager: dispatch dominates there, and every new shape would compile again.
        # Inside a compiled gradient step (SAC(compile=True)) the whole pass is compiled already.
        use_compiled = self.compile_attention and batch >= COMPILE_MIN_BATCH and not th.compiler.is_compiling()
        attend_fn = compiled_attend() if use_compiled else attend
        v, attn = attend_fn(own, query_back, others, encoded_regions, self.logit_scale)
        g = F.layer_norm(self.g(v.view(n_heads, batch, -1)), (self.embed_dim,))
        g = th.addcmul(self.norm_bias, g, self.norm_weight)
        out = self.h(own.view(n_heads, batch, -1) + g)  # (S, B, out)
        out = out.view(k, n_agents, batch, -1).transpose(1, 2)  # (K, B, N, out)

        index = self.global_index(regions.shape[1], attn.device)
        attn = th.gather(attn, -1, index.view(1, n_agents, 1, -1).expand(k, -1, batch, -1))
        return out, attn.transpose(1, 2)


def attend(
    own: th.Tensor, query_back: th.Tensor, others: th.Tensor | None, regions: th.Tensor, logit_scale: float
) -> tuple[th.Tensor, th.Tensor]:
    """Attention of every head over its entities, group by group (the ``(S, B, E, d)`` token tensor is never built).

    :param own: own encodings ``(K, N, B, d)``
    :param query_back: ``W_k^T q_i`` ``(K, N, B, d)``
    :param others: other-agent encodings ``(K, N, B, N - 1, d)`` (``None`` for one agent)
    :param regions: region encodings ``(K, N or 1, B, M, d)``
    :param logit_scale: ``1 / sqrt(d_q)``
    :return: ``v_i = sum_j alpha_ij f_ij`` ``(K, N, B, d)`` and ``alpha`` ``(K, N, B, E)`` in the head's entity order
        ``[self, others, regions]``
    """
    # Batched mat-vec products as broadcast multiply + sum: much faster than matmul with tiny matrices on CPU.
    logits = [(own * query_back).sum(-1, keepdim=True)]
    if others is not None:
        logits.append((others * query_back.unsqueeze(3)).sum(-1))
    logits.append((regions * query_back.unsqueeze(3)).sum(-1))
    attn = th.softmax(th.cat(logits, dim=-1) * logit_scale, dim=-1)
    n_agents = 1 if others is None else 1 + others.shape[3]
    v = attn[..., :1] * own + (attn[..., n_agents:, None] * regions).sum(3)
    if others is not None:
        v = v + (attn[..., 1:n_agents, None] * others).sum(3)
    return v, attn


#: the smallest batch for which ``compile_attention`` uses the compiled kernels
COMPILE_MIN_BATCH = 32


@functools.cache
def compiled_attend() -> Callable[..., tuple[th.Tensor, th.Tensor]]:
    """:func:`attend` through ``torch.compile`` (built once per process; compiled lazily on the first call)."""
    return th.compile(attend, dynamic=False)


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
