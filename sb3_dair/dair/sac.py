"""DAIR SAC: multi-agent soft actor-critic with the disentangled-attention regulariser (paper sections 3.1 and 4.2)."""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np
import stable_baselines3 as sb3
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import DictReplayBufferSamples, GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from sb3_dair.common.transfer import load_transferred
from sb3_dair.common.utils import frozen
from sb3_dair.dair.policies import DairPolicy
from sb3_dair.dair.step import EAGER_PASSES, compiled_passes, planned_updates
from sb3_dair.tools.model_zip import RefusesSlimTraining
from sb3_dair.tools.task_record import RemembersTask
from sb3_dair.validation import check_policy_class, check_sac_arguments

SelfSAC = TypeVar("SelfSAC", bound="SAC")
#: ``compile="auto"`` compiles the step of a ``learn`` call that will take at least this many gradient steps: at
#: ~5-8 ms saved per step (CPU preset), about what a cold compile costs
COMPILE_MIN_UPDATES = 20_000


def check_compile(compile: object) -> bool | str:
    """``compile`` if it is ``True``, ``False`` or ``"auto"``; ``TypeError`` otherwise."""
    if not (isinstance(compile, bool) or compile == "auto"):
        raise TypeError(f"compile must be True, False or 'auto', got {compile!r}")
    return compile  # type: ignore[return-value]


class SAC(RefusesSlimTraining, RemembersTask, sb3.SAC):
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
    :param compile: run the gradient step's forward and backward passes through ``torch.compile`` (the same maths
        in another float order; 1.3-1.4x faster steps at the CPU preset on one thread, see docs/performance.md):
        ``True``, ``False``, or ``"auto"`` (``cpu_preset()``'s): compiled for a ``learn`` call that will take at
        least :data:`COMPILE_MIN_UPDATES` gradient steps, eager for shorter ones, where compiling (10-120 s once
        per process and batch shape) cannot pay, and eager for policies whose step compiling does not speed up
        (``policy.compiled_step_pays``: the per-agent MLPs). Rollouts and evaluation always run eagerly. Saved
        with the model; ``SAC.load(path, compile=False)`` overrides it. Needs a C++ compiler on CPU (triton on CUDA)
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
        compile: bool | str = False,
        **kwargs: Any,
    ) -> None:
        if kwargs.get("use_sde"):
            raise ValueError("sb3_dair.SAC does not support gSDE (use_sde=True)")
        check_policy_class("sb3_dair.SAC", policy, DairPolicy)
        check_sac_arguments(dair_coef, ent_coef, target_entropy, learning_rate=learning_rate, buffer_size=buffer_size,
                            batch_size=batch_size, gamma=gamma, **kwargs)  # fmt: skip
        self.dair_coef = float(dair_coef)
        self.compile = check_compile(compile)
        self._compile_this_learn = False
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

    def _setup_learn(self, total_timesteps: int, *args: Any, **kwargs: Any) -> tuple[int, BaseCallback]:
        total_timesteps, callback = super()._setup_learn(total_timesteps, *args, **kwargs)
        self.compile = check_compile(self.compile)  # SAC.load(path, compile=...) sets it past __init__'s check
        remaining = total_timesteps - self.num_timesteps
        self._compile_this_learn = planned_updates(self, remaining) >= COMPILE_MIN_UPDATES
        return total_timesteps, callback

    @property
    def compiled_step(self) -> bool:
        """Whether gradient steps run compiled now (``compile=True``, or ``"auto"`` in a long enough ``learn``)."""
        if self.compile == "auto":
            return self._compile_this_learn and self.policy.compiled_step_pays
        return bool(self.compile)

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
        """One update of critics, actors and temperatures on a replay batch (paper eqs. 1-8).

        The policy's networks take their input as a tuple of tensors (``actor.tokens(obs)``: ``(robots, regions)``
        for the attention networks, the flattened state for the per-agent MLPs) and return ``attention=None`` when
        they have none (then there is no DAIR term). The differentiable passes are the functions of
        :mod:`sb3_dair.dair.step`, compiled when :attr:`compiled_step`.

        :return: the detached per-agent values ``(N,)`` logged under ``train/`` (``ent_coef_loss`` with learned
            temperatures, ``dair_actor``/``dair_critic`` for networks with attention)
        """
        passes = compiled_passes() if self.compiled_step else EAGER_PASSES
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

        actions_pi, log_prob, actor_attention = passes.actor_pass(actor, tokens, noise)
        # Per-agent temperatures (paper eq. 2), taken before their update, as in SB3
        learned = self.ent_coef_optimizer is not None and self.log_ent_coef is not None
        ent_coef = th.exp(self.log_ent_coef.detach()) if learned else self.ent_coef_tensor

        critic_loss, critic_losses, dair_critic = passes.critic_objective(
            actor, critic, self.critic_target, self.dair_coef, critic_tokens, next_tokens, next_critic_tokens,
            next_noise, ent_coef, replay_data.actions, replay_data.rewards, replay_data.dones, discounts,
        )  # fmt: skip
        critic.optimizer.zero_grad()
        critic_loss.backward()
        critic.optimizer.step()

        with frozen(critic):  # no critic weight gradients in the actor loss
            loss, actor_losses, dair_actor, ent_coef_loss = passes.actor_objective(
                critic, self.dair_coef, critic_tokens, actions_pi, log_prob, actor_attention, ent_coef,
                self.log_ent_coef if learned else None, self.target_entropies,
            )  # fmt: skip
        actor.optimizer.zero_grad()
        if learned:
            self.ent_coef_optimizer.zero_grad()
        loss.backward()
        actor.optimizer.step()
        if learned:
            self.ent_coef_optimizer.step()

        logged = dict(ent_coef=ent_coef)
        if ent_coef_loss is not None:
            logged.update(ent_coef_loss=ent_coef_loss)
        logged.update(actor_loss=actor_losses, critic_loss=critic_losses)
        if dair_actor is not None and dair_critic is not None:
            logged.update(dair_actor=dair_actor, dair_critic=dair_critic / critic.n_critics)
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
        return [*super()._excluded_save_params(), "target_entropies", "_compile_this_learn"]
