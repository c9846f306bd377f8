"""DAIR SAC: multi-agent soft actor-critic with the disentangled-attention regulariser (paper sections 3.1 and 4.2)."""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np
import stable_baselines3 as sb3
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import DictReplayBufferSamples, GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from sb3_dair.common.transfer import load_transferred
from sb3_dair.common.utils import frozen
from sb3_dair.dair.networks import dair_penalty
from sb3_dair.dair.policies import DairPolicy
from sb3_dair.tools.task_record import RemembersTask
from sb3_dair.validation import check_policy_class, check_sac_arguments

SelfSAC = TypeVar("SelfSAC", bound="SAC")


class SAC(RemembersTask, sb3.SAC):
    """Soft Actor-Critic for ``N`` cooperating agents with Disentangled Attention Intrinsic Regularization (DAIR).

    Paper: "DAIR: Disentangled Attention Intrinsic Regularization for Safe and Efficient Bimanual Manipulation"
    (ICLR 2022). Every agent ``i`` has its own squashed-Gaussian actor over its slice of the joint action, twin critics
    ``Q_i(s, a_i)`` and a learnable temperature (target entropy ``-dim(a_i)``); all agents share the env reward. The
    actor and critic losses each add ``dair_coef * sum_{j != i} <alpha_i, alpha_j>^2`` (batch mean), computed from the
    attention of the network being trained. ``dair_coef=0`` is the paper's "Attention" baseline.

    All arguments of :class:`stable_baselines3.SAC` are accepted (forwarded as keyword arguments); the defaults below
    follow the paper. ``policy`` must be :class:`~sb3_dair.DairPolicy` (or its alias ``"DairPolicy"``).

    :param policy: ``DairPolicy`` or ``"DairPolicy"``
    :param env: the environment (an env id, a gymnasium env or a VecEnv) with the bimanual_gym entity observations
    :param learning_rate: Adam learning rate of actor, critics and temperatures (paper: 1e-4)
    :param buffer_size: replay buffer size (paper: 1e6)
    :param batch_size: minibatch size (paper: 512)
    :param gamma: discount factor (paper: 0.98)
    :param dair_coef: weight ``lambda`` of the DAIR term in actor and critic losses (paper: 0.05)
    :param ent_coef: ``"auto"``/``"auto_<init>"`` (one learned temperature per agent) or a float (fixed, all agents)
    :param target_entropy: ``"auto"`` (``-dim(a_i)`` per agent) or a float used for every agent
    :param kwargs: any other argument of :class:`stable_baselines3.SAC`
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"DairPolicy": DairPolicy}
    policy: DairPolicy

    def __init__(
        self,
        policy: str | type[DairPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-4,
        buffer_size: int = 1_000_000,
        batch_size: int = 512,
        gamma: float = 0.98,
        dair_coef: float = 0.05,
        ent_coef: str | float = "auto",
        target_entropy: str | float = "auto",
        **kwargs: Any,
    ) -> None:
        if kwargs.get("use_sde"):
            raise ValueError("sb3_dair.SAC does not support gSDE (use_sde=True)")
        check_policy_class("sb3_dair.SAC", policy, DairPolicy)
        check_sac_arguments(dair_coef, ent_coef, target_entropy, learning_rate=learning_rate, buffer_size=buffer_size,
                            batch_size=batch_size, gamma=gamma, **kwargs)  # fmt: skip
        self.dair_coef = float(dair_coef)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            batch_size=batch_size,
            gamma=gamma,
            ent_coef=ent_coef,
            target_entropy=target_entropy,
            **kwargs,
        )

    def _get_policy_from_name(self, policy_name: str) -> type[BasePolicy]:
        if policy_name not in self.policy_aliases:
            raise TypeError(
                f"sb3_dair.SAC needs policy=DairPolicy (or 'DairPolicy'), got {policy_name!r}; the SAC+MLP baseline "
                "is stock stable_baselines3.SAC('MultiInputPolicy', env)"
            )
        return self.policy_aliases[policy_name]

    def _setup_model(self) -> None:
        if not (isinstance(self.policy_class, type) and issubclass(self.policy_class, DairPolicy)):
            raise TypeError(
                f"sb3_dair.SAC needs policy=DairPolicy (or 'DairPolicy'), got {self.policy_class}; the SAC+MLP "
                "baseline is stock stable_baselines3.SAC('MultiInputPolicy', env)"
            )
        target_entropy = self.target_entropy  # SB3 overwrites it with the joint -dim(A); keep the user's value
        # A numeric placeholder: for "auto" SB3 reads self.env.action_space, and there is no env in SAC.load(path).
        self.target_entropy = -float(np.prod(self.action_space.shape))
        super()._setup_model()
        self.target_entropy = target_entropy
        n_agents, action_dim = self.policy.n_agents, self.policy.actor.agent_action_dim
        per_agent = -float(action_dim) if target_entropy == "auto" else float(target_entropy)
        self.target_entropies = th.full((n_agents,), per_agent, device=self.device)
        # One temperature per agent (replaces SB3's single temperature).
        if self.ent_coef_optimizer is not None:
            init_value = float(self.ent_coef.split("_")[1]) if "_" in self.ent_coef else 1.0  # type: ignore[union-attr]
            self.log_ent_coef = th.log(th.full((n_agents,), init_value, device=self.device)).requires_grad_(True)
            self.ent_coef_optimizer = th.optim.Adam([self.log_ent_coef], lr=self.lr_schedule(1), fused=True)
        else:
            self.ent_coef_tensor = th.full((n_agents,), float(self.ent_coef), device=self.device)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers += [self.ent_coef_optimizer]
        self._update_learning_rate(optimizers)

        # Log values stay on the device, one dict of (N,) tensors per step, copied to the host once per call: a copy
        # per value and step would synchronise a GPU six times per gradient step.
        rows: list[dict[str, th.Tensor]] = []
        critic_params, target_params = list(self.critic.parameters()), list(self.critic_target.parameters())
        for gradient_step in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            rows.append(self._gradient_step(replay_data))
            if gradient_step % self.target_update_interval == 0:
                with th.no_grad():  # polyak_update's formula in two fused ops instead of two ops per tensor
                    th._foreach_mul_(target_params, 1.0 - self.tau)
                    th._foreach_add_(target_params, critic_params, alpha=self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if not rows:
            return
        keys = list(rows[0])
        means = th.stack([th.stack([row[key] for row in rows]).mean(dim=0) for key in keys]).cpu().numpy()
        for key, per_agent in zip(keys, means, strict=True):
            total = per_agent.mean() if key == "ent_coef" else per_agent.sum()
            self.logger.record(f"train/{key}", float(total))
            for i, value in enumerate(per_agent):
                self.logger.record(f"train/{key}_{i}", float(value))

    def _gradient_step(self, replay_data: DictReplayBufferSamples) -> dict[str, th.Tensor]:
        """One update of temperatures, critics and actors on a replay batch (paper eqs. 1-8).

        The policy's networks take their input as a tuple of tensors (``actor.tokens(obs)``: ``(robots, regions)``
        for the attention networks, the flattened state for the per-agent MLPs) and return ``attention=None`` when
        they have none (then there is no DAIR term).

        :return: the detached per-agent values ``(N,)`` logged under ``train/`` (``ent_coef_loss`` with learned
            temperatures, ``dair_actor``/``dair_critic`` for networks with attention)
        """
        discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
        actor, critic = self.actor, self.critic
        tokens = actor.tokens(replay_data.observations)
        next_tokens = actor.tokens(replay_data.next_observations)
        if self.policy.tokens_are_shared:
            critic_tokens, next_critic_tokens = tokens, next_tokens
        else:
            critic_tokens = critic.tokens(replay_data.observations)
            next_critic_tokens = self.critic_target.tokens(replay_data.next_observations)
        # The noise of both reparametrised samples, drawn in the order the actor uses them.
        batch, device = tokens[0].shape[0], tokens[0].device
        noise, next_noise = actor.noise(batch, device), actor.noise(batch, device)

        # Actor pass: per-agent actions, log-probabilities (B, N) and attention (B, N, E)
        actions_pi, log_prob, actor_attention = actor.sample(*tokens, noise)

        # Per-agent temperatures (paper eq. 2)
        logged: dict[str, th.Tensor] = {}
        if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
            ent_coef = th.exp(self.log_ent_coef.detach())
            ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropies).detach()).mean(0)
            self.ent_coef_optimizer.zero_grad()
            ent_coef_loss.sum().backward()
            self.ent_coef_optimizer.step()
            logged.update(ent_coef=ent_coef, ent_coef_loss=ent_coef_loss.detach())
        else:
            ent_coef = self.ent_coef_tensor
            logged.update(ent_coef=ent_coef)

        # Soft Bellman targets per agent with the shared reward (paper eqs. 3-4)
        with th.no_grad():
            next_actions, next_log_prob, _ = actor.sample(*next_tokens, next_noise)
            next_q = self.critic_target.q_values(*next_critic_tokens, next_actions)[0].min(dim=0).values  # (B, N)
            next_q = next_q - ent_coef * next_log_prob
            target_q = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q

        # Critic loss + DAIR on the critics' attention (paper eq. 7, right)
        current_q, critic_attention = critic.q_values(*critic_tokens, replay_data.actions)  # (K, B, N), (K, B, N, E)
        critic_losses = 0.5 * (current_q - target_q).square().mean(dim=1).sum(dim=0)  # (N,)
        critic_loss = critic_losses.sum()
        if critic_attention is not None:
            dair_critic = dair_penalty(critic_attention).mean(dim=1).sum(dim=0)  # (N,), summed over twin critics
            if self.dair_coef > 0:
                critic_loss = critic_loss + self.dair_coef * dair_critic.sum()
        critic.optimizer.zero_grad()
        critic_loss.backward()
        critic.optimizer.step()

        # Actor loss + DAIR on the actor's attention (paper eqs. 1 and 7, left); no critic weight gradients
        with frozen(critic):
            min_q_pi = critic.q_values(*critic_tokens, actions_pi)[0].min(dim=0).values  # (B, N)
        actor_losses = (ent_coef * log_prob - min_q_pi).mean(dim=0)  # (N,)
        actor_loss = actor_losses.sum()
        if actor_attention is not None:
            dair_actor = dair_penalty(actor_attention).mean(dim=0)  # (N,)
            if self.dair_coef > 0:
                actor_loss = actor_loss + self.dair_coef * dair_actor.sum()
        actor.optimizer.zero_grad()
        actor_loss.backward()
        actor.optimizer.step()

        logged.update(actor_loss=actor_losses.detach(), critic_loss=critic_losses.detach())
        if actor_attention is not None and critic_attention is not None:
            logged.update(dair_actor=dair_actor.detach(), dair_critic=dair_critic.detach() / critic.n_critics)
        return logged

    @classmethod
    def load_transfer(cls, path: str, env: GymEnv | str, device: str = "auto", **kwargs: Any) -> SAC:
        """Load a model saved with ``M`` objects onto the same task with ``M'`` objects (see
        :func:`sb3_dair.dair.transfer.transfer`); ``ValueError`` when the task layout differs."""
        return load_transferred(cls, path, env, device=device, **kwargs)

    def get_attention(
        self, observation: dict[str, np.ndarray], network: str = "actor", actions: np.ndarray | None = None
    ) -> np.ndarray:
        """Attention probabilities ``alpha``: ``(B, N, N + M)`` for the actor, ``(n_critics, B, N, N + M)`` for the
        critics (see :meth:`sb3_dair.DairPolicy.get_attention`)."""
        return self.policy.get_attention(observation, network=network, actions=actions)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "target_entropies"]
