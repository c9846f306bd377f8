"""The three differentiable passes of :class:`sb3_dair.SAC`'s gradient step, run eagerly or through ``torch.compile``.

One step is: the actor pass on the batch (:func:`actor_pass`), the critic objective with its soft Bellman target
(:func:`critic_objective`, backward, critic optimiser step), then the actor and temperature objective through the
updated, frozen critics (:func:`actor_objective`, backward, actor and temperature optimiser steps). Each pass is one
compiled region with its own backward: a single region for the whole step cannot work, because the actor pass's graph
is differentiated after the critic update, by a second backward that a joint forward-backward graph would have
freed.

The functions are plain tensor code, shared by the eager and the compiled path, so both compute the same maths (in
another float summation order). ``torch.compile`` is applied to them once per process (:func:`compiled_passes`):
dynamo's cache belongs to the function's code, so every model of the process shares the compiled kernels for its
shapes. Nothing is compiled for rollouts: ``predict`` on a few envs runs eagerly, where dispatch, not arithmetic,
dominates.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import torch as th
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFrequencyUnit
from torch import nn

from sb3_dair.dair.networks import dair_penalty


class StepPasses(NamedTuple):
    """The step's three passes (eager functions or their compiled versions)."""

    actor_pass: object
    critic_objective: object
    actor_objective: object


def actor_pass(
    actor: nn.Module, tokens: tuple[th.Tensor, ...], noise: th.Tensor
) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
    """Reparametrised joint actions ``(B, N * a)``, per-agent log-probabilities ``(B, N)`` and the actor's attention
    ``(B, N, E)`` (``None`` without attention) for a batch of tokens."""
    return actor.sample(*tokens, noise)


def critic_objective(
    actor: nn.Module,
    critic: nn.Module,
    critic_target: nn.Module,
    dair_coef: float,
    critic_tokens: tuple[th.Tensor, ...],
    next_tokens: tuple[th.Tensor, ...],
    next_critic_tokens: tuple[th.Tensor, ...],
    next_noise: th.Tensor,
    ent_coef: th.Tensor,
    actions: th.Tensor,
    rewards: th.Tensor,
    dones: th.Tensor,
    discounts: th.Tensor | float,
) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
    """Critic loss with the DAIR term on the critics' attention (paper eq. 7, right) and its soft Bellman target per
    agent with the shared reward (eqs. 3-4).

    :return: the loss to differentiate, the per-agent critic losses ``(N,)`` and DAIR terms ``(N,)`` (summed over the
        twin critics; ``None`` without attention), both detached
    """
    with th.no_grad():
        next_actions, next_log_prob, _ = actor.sample(*next_tokens, next_noise)
        next_q = critic_target.q_values(*next_critic_tokens, next_actions)[0].min(dim=0).values  # (B, N)
        next_q = next_q - ent_coef * next_log_prob
        target_q = rewards + (1 - dones) * discounts * next_q
    current_q, attention = critic.q_values(*critic_tokens, actions)  # (K, B, N), (K, B, N, E)
    losses = 0.5 * (current_q - target_q).square().mean(dim=1).sum(dim=0)  # (N,)
    loss = losses.sum()
    if attention is None:
        return loss, losses.detach(), None
    dair = dair_penalty(attention).mean(dim=1).sum(dim=0)  # (N,)
    if dair_coef > 0:
        loss = loss + dair_coef * dair.sum()
    return loss, losses.detach(), dair.detach()


def actor_objective(
    critic: nn.Module,
    dair_coef: float,
    critic_tokens: tuple[th.Tensor, ...],
    actions_pi: th.Tensor,
    log_prob: th.Tensor,
    attention: th.Tensor | None,
    ent_coef: th.Tensor,
    log_ent_coef: th.Tensor | None,
    target_entropies: th.Tensor,
) -> tuple[th.Tensor, th.Tensor, th.Tensor | None, th.Tensor | None]:
    """Actor loss with the DAIR term on the actor's attention (paper eqs. 1 and 7, left), plus the per-agent
    temperature loss (eq. 2) when the temperatures are learned.

    The two losses share one backward: the temperature loss reaches only ``log_ent_coef`` (the log-probabilities enter
    it detached), and the actor loss uses the temperatures detached, so the sum gives each its own gradient.

    :param critic: the critics, with their weights frozen by the caller (the actor loss needs only input gradients)
    :return: the loss to differentiate, and detached per-agent actor losses ``(N,)``, DAIR terms ``(N,)`` (``None``
        without attention) and temperature losses ``(N,)`` (``None`` with fixed temperatures)
    """
    min_q_pi = critic.q_values(*critic_tokens, actions_pi)[0].min(dim=0).values  # (B, N)
    losses = (ent_coef * log_prob - min_q_pi).mean(dim=0)  # (N,)
    loss = losses.sum()
    dair = None
    if attention is not None:
        dair = dair_penalty(attention).mean(dim=0)  # (N,)
        if dair_coef > 0:
            loss = loss + dair_coef * dair.sum()
        dair = dair.detach()
    ent_coef_loss = None
    if log_ent_coef is not None:
        ent_coef_loss = -(log_ent_coef * (log_prob + target_entropies).detach()).mean(0)
        loss = loss + ent_coef_loss.sum()
        ent_coef_loss = ent_coef_loss.detach()
    return loss, losses.detach(), dair, ent_coef_loss


EAGER_PASSES = StepPasses(actor_pass, critic_objective, actor_objective)


@functools.cache
def compiled_passes() -> StepPasses:
    """The three passes through ``torch.compile`` (built once per process, compiled on the first call per input
    shape; static shapes: a training batch never changes size)."""
    return StepPasses(*(th.compile(function, dynamic=False) for function in EAGER_PASSES))


def planned_updates(model: OffPolicyAlgorithm, env_steps: int) -> int:
    """The gradient steps ``model`` takes over ``env_steps`` more env steps (counted over all envs) past its
    ``learning_starts``: ``gradient_steps`` per rollout of ``train_freq`` (``-1``: one per env step collected). With
    a ``train_freq`` in episodes, an episode counts as the env's ``max_episode_steps`` (one step if it has none)."""
    env_steps = min(env_steps, env_steps + model.num_timesteps - model.learning_starts)
    if env_steps <= 0:
        return 0
    per_rollout = model.train_freq.frequency * model.n_envs  # type: ignore[union-attr]
    if model.train_freq.unit == TrainFrequencyUnit.EPISODE:  # type: ignore[union-attr]
        spec = model.get_env().get_attr("spec")[0] if model.get_env() is not None else None
        per_rollout *= getattr(spec, "max_episode_steps", None) or 1
    rollouts = env_steps // per_rollout
    return rollouts * (per_rollout if model.gradient_steps == -1 else model.gradient_steps)
