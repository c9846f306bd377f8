"""MADDPG (Lowe et al., 2017) with MLP networks, the paper's baseline, as a Stable-Baselines3 algorithm."""

from __future__ import annotations

from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.noise import ActionNoise, NormalActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples, Schedule
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.td3.td3 import TD3

from sb3_dair.common.utils import frozen
from sb3_dair.maddpg.policies import MADDPGPolicy, MlpPolicy, MultiAgentActor, MultiAgentCritic, MultiInputPolicy
from sb3_dair.tools.model_zip import RefusesSlimTraining
from sb3_dair.tools.task_record import RemembersTask
from sb3_dair.validation import check_agent_count, check_maddpg_arguments, check_policy_class

SelfMADDPG = TypeVar("SelfMADDPG", bound="MADDPG")

OtherActions = Literal["buffer", "current"]


class MADDPG(RefusesSlimTraining, RemembersTask, TD3):
    """
    Multi-Agent Deep Deterministic Policy Gradient (MADDPG) for a joint action space.

    Paper: https://arxiv.org/abs/1706.02275 (Lowe et al., 2017, "Multi-Agent Actor-Critic for Mixed
    Cooperative-Competitive Environments").

    The joint action space ``Box(-1, 1, (N * a,))`` is split into ``N`` equal slices; agent ``i`` owns
    ``[i * a, (i + 1) * a)``. Each agent has a deterministic MLP actor ``mu_i(s)`` from the (flattened) state to its
    slice and a centralised critic ``Q_i(s, a_1, ..., a_N)``; all agents are trained on the shared env reward.
    The critic targets are ``r + gamma * (1 - done) * Q'_i(s', mu'_1(s'), ..., mu'_N(s'))`` with target networks
    updated by polyak averaging, and exploration adds Gaussian noise to the joint action.

    **Other agents' actions in the actor update.** Agent ``i``'s actor loss is
    ``-Q_i(s, a_1, ..., mu_i(s), ..., a_N)``. With ``other_actions="buffer"`` (the default, Lowe et al. 2017,
    Algorithm 1: ``a_i = mu_i(o_i^j)`` and the other ``a_k`` are those of the sampled transition) the ``a_k``,
    ``k != i``, come from the replay batch, which keeps each agent's gradient the decentralised policy gradient of
    the paper's derivation, with the others' behaviour as experienced. With ``other_actions="current"`` they are the
    current actors' actions ``mu_k(s)``, which tracks the other agents' present policies instead. Either way the
    other actions are constants for agent ``i``'s loss: each actor's gradient reaches only its own parameters.

    **TD3 options.** ``n_critics=2`` in ``policy_kwargs`` gives each agent twin critics (the target takes their
    minimum), ``target_policy_noise > 0`` adds clipped Gaussian target policy smoothing, ``policy_delay > 1`` delays
    the actor and target updates. The defaults (one critic, no smoothing, no delay) are the original MADDPG.

    :param policy: The policy model to use (``"MultiInputPolicy"`` for bimanual_gym Dict observations,
        ``"MlpPolicy"`` for Box observations)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: learning rate for the Adam optimizers of the actors and the critics,
        it can be a function of the current progress remaining (from 1 to 0)
    :param n_agents: number of agents; read from ``observation_space["robots"]`` (bimanual_gym entity layout) when
        ``None``, required for other observation spaces
    :param other_actions: where the other agents' actions in each actor's loss come from:
        ``"buffer"`` (sampled transition, original MADDPG) or ``"current"`` (current actors)
    :param exploration_noise_std: standard deviation of the Gaussian exploration noise used when
        ``action_noise`` is ``None`` (0 disables it)
    :param action_noise: explicit action noise (overrides ``exploration_noise_std``)
    :param policy_delay: actors and targets are updated once every ``policy_delay`` critic updates
    :param target_policy_noise: standard deviation of the target policy smoothing noise (0: off)
    :param target_noise_clip: limit for the absolute value of the target policy smoothing noise
    :param policy_kwargs: additional arguments for the policy, e.g. ``net_arch`` or ``n_critics``
        (see :class:`sb3_dair.maddpg.policies.MADDPGPolicy`)
    :param kwargs: the other arguments of :class:`stable_baselines3.TD3` (``buffer_size``, ``learning_starts``,
        ``batch_size``, ``tau``, ``gamma``, ``train_freq``, ``gradient_steps``, ``replay_buffer_class``,
        ``replay_buffer_kwargs``, ``tensorboard_log``, ``verbose``, ``seed``, ``device``, ...)
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }
    policy: MADDPGPolicy
    actor: MultiAgentActor
    actor_target: MultiAgentActor
    critic: MultiAgentCritic
    critic_target: MultiAgentCritic

    def __init__(
        self,
        policy: str | type[MADDPGPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        n_agents: int | None = None,
        other_actions: OtherActions = "buffer",
        exploration_noise_std: float = 0.1,
        action_noise: ActionNoise | None = None,
        policy_delay: int = 1,
        target_policy_noise: float = 0.0,
        target_noise_clip: float = 0.5,
        policy_kwargs: dict[str, Any] | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        check_policy_class("MADDPG", policy, MADDPGPolicy)
        check_maddpg_arguments(n_agents, exploration_noise_std, policy_delay, target_policy_noise, target_noise_clip,
                               learning_rate=learning_rate, **kwargs)  # fmt: skip
        if other_actions not in ("buffer", "current"):
            raise ValueError(f"other_actions must be 'buffer' or 'current', got {other_actions!r}")
        policy_kwargs = {} if policy_kwargs is None else dict(policy_kwargs)
        if n_agents is not None:
            policy_kwargs["n_agents"] = n_agents
        super().__init__(
            policy,
            env,
            learning_rate,
            action_noise=action_noise,
            policy_delay=policy_delay,
            target_policy_noise=target_policy_noise,
            target_noise_clip=target_noise_clip,
            policy_kwargs=policy_kwargs,
            _init_setup_model=False,
            **kwargs,
        )
        check_agent_count(n_agents, getattr(self, "observation_space", None))  # no env when loading a model
        self.n_agents = n_agents
        self.other_actions = other_actions
        self.exploration_noise_std = exploration_noise_std
        if self.action_noise is None and exploration_noise_std > 0 and getattr(self, "action_space", None) is not None:
            action_dim = get_action_dim(self.action_space)
            self.action_noise = NormalActionNoise(np.zeros(action_dim), exploration_noise_std * np.ones(action_dim))
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self.n_agents = self.policy.n_agents

    def actor_losses(self, replay_data: ReplayBufferSamples) -> th.Tensor:
        """Per-agent actor losses ``(n_agents,)``: ``-Q_i(s, a_1, ..., mu_i(s), ..., a_N)`` averaged over the batch.

        Agent ``i``'s own slice comes from its current actor; the other slices from the batch (``"buffer"``) or from
        the detached current actors (``"current"``), so that loss ``i`` depends on actor ``i``'s parameters only.
        """
        batch_size = replay_data.actions.shape[0]
        n_agents = self.n_agents
        policy_actions = self.actor(replay_data.observations).view(batch_size, n_agents, -1)
        if self.other_actions == "buffer":
            others = replay_data.actions.view(batch_size, n_agents, -1)
        else:
            others = policy_actions.detach()
        # joint[i] is the joint action seen by agent i's critic: own slice from mu_i, the others' from `others`
        own = th.eye(n_agents, dtype=th.bool, device=self.device).view(n_agents, 1, n_agents, 1)
        joint = th.where(own, policy_actions.unsqueeze(0), others.unsqueeze(0))
        q_values = self.critic.q1_forward(replay_data.observations, joint.reshape(n_agents, batch_size, -1))
        return -q_values.mean(dim=0)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)

        # Update learning rate according to lr schedule
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])

        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            # Sample replay buffer
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma

            with th.no_grad():
                # Joint target action, with optional clipped target policy smoothing noise
                next_actions = self.actor_target(replay_data.next_observations)
                if self.target_policy_noise > 0:
                    noise = th.randn_like(next_actions) * self.target_policy_noise
                    next_actions = (next_actions + noise.clamp(-self.target_noise_clip, self.target_noise_clip)).clamp(
                        -1, 1
                    )
                # Each agent's target: min over its critics; the reward is shared, (B, 1) broadcasts to (B, N)
                next_q_values = th.stack(self.critic_target(replay_data.next_observations, next_actions)).amin(dim=0)
                target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values

            # Sum over agents (and critics) of each critic's mean squared TD error
            current_q_values = self.critic(replay_data.observations, replay_data.actions)
            critic_loss = sum(((q - target_q_values) ** 2).mean(dim=0).sum() for q in current_q_values)
            assert isinstance(critic_loss, th.Tensor)
            critic_losses.append(critic_loss.detach())

            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            # Delayed policy updates
            if self._n_updates % self.policy_delay == 0:
                # The critics only pass gradients to the actions here: no need for their weight gradients
                with frozen(self.critic.q_networks):
                    actor_loss = self.actor_losses(replay_data).sum()
                actor_losses.append(actor_loss.detach())

                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()

                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
                # Copy running stats, see SB3 GH issue #996
                polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
                polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)

        # Losses are averaged over the agents (the optimised losses are their sums); the values stay on the device
        # until here, so a GPU is synchronised once per call, not once per gradient step.
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if len(actor_losses) > 0:
            self.logger.record("train/actor_loss", th.stack(actor_losses).mean().item() / self.n_agents)
        if len(critic_losses) > 0:
            self.logger.record("train/critic_loss", th.stack(critic_losses).mean().item() / self.n_agents)

    def learn(
        self: SelfMADDPG,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "MADDPG",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMADDPG:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
