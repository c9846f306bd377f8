"""A plain, readable implementation of DAIR's networks and losses, written from the paper's equations.

It reads the parameters of a trained-ready :class:`sb3_dair.SAC` model but computes everything with per-agent,
per-critic and per-entity Python loops and textbook formulas (explicit keys ``W_k f_ij``, ``log(1 - tanh(u)^2)``),
so that the batched, restructured training step can be checked against it (``tests/test_fast_step.py``).

Paper (ICLR 2022), section 4: agent ``i``'s network encodes its own state ``f_ii(s_i)`` (critic: ``f_ii(s_i, a_i)``),
the other agents ``f_ij(s_j)`` and the regions ``f_ij(x_j)``; ``alpha_i = softmax_j(q_i . k_ij / sqrt(d))`` with
``q_i = W_q f_ii``, ``k_ij = W_k f_ij``; output ``h_i(f_ii + LayerNorm(g_i(sum_j alpha_ij f_ij)))``. Losses: SAC per
agent with the shared reward and per-agent temperatures, plus ``lambda * sum_{j != i} <alpha_i, sg(alpha_j)>^2``.
"""

from __future__ import annotations

import math

import torch as th
from torch.nn import functional as F


def _mlp(module, index: int, x: th.Tensor, last_activation: bool) -> th.Tensor:
    """Stack ``index`` of a ``StackedMLP`` on ``x`` ``(B, in)``."""
    hidden = th.relu(x @ module.fc1.weight[index] + module.fc1.bias[index])
    out = hidden @ module.fc2.weight[index] + module.fc2.bias[index]
    return th.relu(out) if last_activation else out


def reference_network(net, robots: th.Tensor, regions: th.Tensor, own_extra: th.Tensor | None = None):
    """Outputs ``(K, B, N, out)`` and attention ``(K, B, N, N + M)`` of an ``EntityAttentionNet``, agent by agent.

    :param net: the ``EntityAttentionNet`` whose parameters are used
    :param robots: ``(B, N, robot_dim)``
    :param regions: region tokens ``(B, M, region_dim)``
    :param own_extra: the critic's per-agent actions ``(B, N, a)``
    """
    n_agents, n_regions = robots.shape[1], regions.shape[1]
    outputs, attentions = [], []
    for k in range(net.n_copies):
        out_k, attention_k = [], []
        for i in range(n_agents):
            head = k * n_agents + i
            enc = k if net.share_encoders else head
            own_input = robots[:, i] if own_extra is None else th.cat([robots[:, i], own_extra[:, i]], -1)
            own = _mlp(net.own_encoder, enc, own_input, True)
            tokens = []
            for j in range(n_agents):
                tokens.append(own if j == i else _mlp(net.other_encoder, enc, robots[:, j], True))
            for m in range(n_regions):
                tokens.append(_mlp(net.region_encoder, enc, regions[:, m], True))
            query = own @ net.w_q.weight[enc] + net.w_q.bias[enc]
            logits = th.stack([(token @ net.w_k.weight[enc] * query).sum(-1) for token in tokens], -1)
            alpha = th.softmax(logits / math.sqrt(net.attention_dim), -1)
            v = sum(alpha[:, j : j + 1] * token for j, token in enumerate(tokens))
            g = F.layer_norm(v @ net.g.weight[head] + net.g.bias[head], (net.embed_dim,))
            g = g * net.norm_weight[head] + net.norm_bias[head]
            out_k.append(_mlp(net.h, head, own + g, False))
            attention_k.append(alpha)
        outputs.append(th.stack(out_k, 1))
        attentions.append(th.stack(attention_k, 1))
    return th.stack(outputs), th.stack(attentions)


def reference_penalty(attention: th.Tensor) -> th.Tensor:
    """``(..., N)``: ``sum_{j != i} <alpha_i, sg(alpha_j)>^2`` (paper eq. 6), the others' attention detached."""
    n_agents = attention.shape[-2]
    terms = []
    for i in range(n_agents):
        total = th.zeros(attention.shape[:-2], dtype=attention.dtype)
        for j in range(n_agents):
            if j != i:
                total = total + (attention[..., i, :] * attention[..., j, :].detach()).sum(-1) ** 2
        terms.append(total)
    return th.stack(terms, -1)


def reference_policy(actor, robots, regions, noise):
    """Reparametrised tanh-Gaussian sample per agent: actions ``(B, N * a)``, log-probs ``(B, N)``, attention."""
    out, attention = reference_network(actor.net, robots, regions)
    mean, log_std = out[0].chunk(2, -1)
    log_std = log_std.clamp(-20, 2)
    std = log_std.exp()
    u = mean + std * noise
    normal = th.distributions.Normal(mean, std)
    log_prob = (normal.log_prob(u) - th.log(1 - th.tanh(u) ** 2)).sum(-1)
    return th.tanh(u).flatten(1), log_prob, attention[0]


def reference_losses(model, batch, noise: th.Tensor, next_noise: th.Tensor) -> dict[str, th.Tensor]:
    """The paper's per-agent losses on one replay batch, with the model's current parameters.

    :return: ``ent_coef_loss``, ``critic_loss``, ``actor_loss`` (``(N,)`` each, before the DAIR term),
        ``dair_critic`` (summed over critic copies), ``dair_actor`` (``(N,)``) and the scalar objectives
        ``critic_objective`` / ``actor_objective`` / ``ent_objective`` that are differentiated
    """
    policy = model.policy
    robots, regions = policy.actor.tokens(batch.observations)
    next_robots, next_regions = policy.actor.tokens(batch.next_observations)
    n_agents = robots.shape[1]
    coef = model.dair_coef

    actions_pi, log_prob, actor_attention = reference_policy(policy.actor, robots, regions, noise)
    log_alpha = model.log_ent_coef
    alpha = log_alpha.detach().exp()
    ent_coef_loss = -(log_alpha * (log_prob + model.target_entropies).detach()).mean(0)

    def own_actions(actions):
        return actions.reshape(actions.shape[0], n_agents, -1)

    with th.no_grad():
        next_actions, next_log_prob, _ = reference_policy(policy.actor, next_robots, next_regions, next_noise)
        next_q = reference_network(policy.critic_target.net, next_robots, next_regions, own_actions(next_actions))[0]
        soft_value = next_q.squeeze(-1).min(0).values - alpha * next_log_prob
        target = batch.rewards + (1 - batch.dones) * model.gamma * soft_value

    q, critic_attention = reference_network(policy.critic.net, robots, regions, own_actions(batch.actions))
    q = q.squeeze(-1)
    critic_loss = sum(0.5 * ((q[k] - target) ** 2).mean(0) for k in range(q.shape[0]))
    dair_critic = sum(reference_penalty(critic_attention[k]).mean(0) for k in range(q.shape[0]))

    q_pi = reference_network(policy.critic.net, robots, regions, own_actions(actions_pi))[0].squeeze(-1)
    actor_loss = (alpha * log_prob - q_pi.min(0).values).mean(0)
    dair_actor = reference_penalty(actor_attention).mean(0)
    return dict(
        ent_coef_loss=ent_coef_loss,
        critic_loss=critic_loss,
        actor_loss=actor_loss,
        dair_critic=dair_critic,
        dair_actor=dair_actor,
        ent_objective=ent_coef_loss.sum(),
        critic_objective=critic_loss.sum() + coef * dair_critic.sum(),
        actor_objective=actor_loss.sum() + coef * dair_actor.sum(),
    )
