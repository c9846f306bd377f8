"""DairPolicy: per-agent entity-attention actor and twin critics for :class:`sb3_dair.SAC`."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from bimanual_gym.layout import EntityLayout
from sb3_dair.common.agents import agent_action_dim
from sb3_dair.common.distributions import LOG_STD_MAX, LOG_STD_MIN, agent_major_noise, squashed_gaussian
from sb3_dair.common.utils import check_input_scale
from sb3_dair.dair.networks import EntityAttentionNet
from sb3_dair.validation import check_network_widths

WRONG_ALGORITHM = (
    "DairPolicy needs per-agent log-probabilities, temperatures and the DAIR term, which stable_baselines3.SAC does "
    "not compute: train it with sb3_dair.SAC (`from sb3_dair import SAC, DairPolicy; SAC(DairPolicy, env, ...)`)."
)


class EntityExtractor(BaseFeaturesExtractor):
    """Parameter-free extractor turning the bimanual_gym Dict observation into entity tokens.

    Returns ``(robots, regions)`` with ``robots`` ``(B, N, robot_dim)`` and the region tokens ``(B, M, region_dim)``,
    ``region_m = concat(achieved_goal[m], regions[m], desired_goal[m])`` (see :mod:`bimanual_gym.layout`).
    ``M`` is read from the observation itself, so the same module works for any number of regions.

    Every token is multiplied by ``input_scale``. The paper does not say how inputs are normalised; bimanual_gym
    reports positions in metres (a few tenths on the table) and velocities times the control period (hundredths), so
    at the default PyTorch initialisation the first layers see tiny inputs. A fixed scale (unlike running
    normalisation statistics) does not depend on ``M`` and keeps transfer across object counts exact.

    :param observation_space: a Dict space following :class:`bimanual_gym.layout.EntityLayout`
    :param input_scale: factor applied to every token (``cpu_preset()`` uses 10: table positions become O(1))
    """

    def __init__(self, observation_space: spaces.Dict, input_scale: float = 1.0) -> None:
        super().__init__(observation_space, features_dim=1)  # features_dim is unused by the DAIR networks
        self.layout = EntityLayout.from_space(observation_space)
        self.input_scale = check_input_scale(input_scale)

    def forward(self, observations: dict[str, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:  # type: ignore[override]
        robots, regions = observations["robots"], observations["regions"]
        batch, n_regions = regions.shape[0], regions.shape[1]
        achieved = observations["achieved_goal"].reshape(batch, n_regions, -1)
        desired = observations["desired_goal"].reshape(batch, n_regions, -1)
        tokens = th.cat([achieved, regions, desired], dim=-1)
        if self.input_scale == 1.0:  # five extractor calls per gradient step: skip two no-op multiplies
            return robots, tokens
        return robots * self.input_scale, tokens * self.input_scale


class _DairNet(BaseModel):
    """Common part of the DAIR actor and critic: layout checks and the attention network.

    A ``BaseModel`` (the critic is one, as in sb3-contrib's TQC); the actor adds ``BasePolicy`` for ``predict``.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: EntityExtractor,
        features_dim: int,
        net_kwargs: dict[str, Any],
        normalize_images: bool = True,
        **base_kwargs: Any,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
            **base_kwargs,  # the actor's squash_output (BasePolicy)
        )
        self.layout = EntityLayout.from_space(observation_space)
        self.n_agents = self.layout.n_robots
        self.agent_action_dim = agent_action_dim(action_space, self.n_agents)
        self.net_kwargs = net_kwargs

    def tokens(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """Robot tokens ``(B, N, robot_dim)`` and region tokens ``(B, M, region_dim)`` of an observation batch."""
        return self.extract_features(obs, self.features_extractor)  # type: ignore[return-value]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(features_extractor=self.features_extractor, features_dim=1, net_kwargs=self.net_kwargs)
        return data


class DairActor(_DairNet, BasePolicy):
    """Per-agent squashed-Gaussian actors ``pi_i(a_i | s)`` over the agents' action slices (paper eq. 4).

    :param observation_space: entity Dict space
    :param action_space: joint ``Box(N * a)``; agent ``i`` owns ``[i * a, (i + 1) * a)``
    :param features_extractor: :class:`EntityExtractor`
    :param features_dim: unused (SB3 interface)
    :param net_kwargs: keyword arguments of :class:`~sb3_dair.dair.networks.EntityAttentionNet`
    :param normalize_images: unused (SB3 interface)
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: EntityExtractor,
        features_dim: int,
        net_kwargs: dict[str, Any],
        normalize_images: bool = True,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor,
            features_dim,
            net_kwargs,
            normalize_images,
            squash_output=True,
        )
        layout = self.layout
        self.net = EntityAttentionNet(
            layout.n_robots, layout.robot_dim, layout.region_dim, 2 * self.agent_action_dim, n_copies=1, **net_kwargs
        )

    def forward_dair(self, obs: PyTorchObs, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Sample joint actions with per-agent log-probabilities and the actor's attention.

        :return: actions ``(B, N * a)`` in ``[-1, 1]``, log-probabilities ``(B, N)``, attention ``(B, N, N + M)``
        """
        robots, regions = self.tokens(obs)
        return self.sample(robots, regions, None if deterministic else self.noise(robots.shape[0], robots.device))

    def noise(self, batch_size: int, device: th.device | str) -> th.Tensor:
        """Standard normal noise ``(B, N, a)`` for :meth:`sample` (see
        :func:`~sb3_dair.common.distributions.agent_major_noise`)."""
        return agent_major_noise(self.n_agents, batch_size, self.agent_action_dim, device)

    def sample(
        self, robots: th.Tensor, regions: th.Tensor, noise: th.Tensor | None
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Joint actions, per-agent log-probabilities and attention from entity tokens (see :meth:`forward_dair`).

        :param robots: robot tokens ``(B, N, robot_dim)`` (from :meth:`tokens`)
        :param regions: region tokens ``(B, M, region_dim)``
        :param noise: standard normal noise ``(B, N, a)`` of the reparametrised sample (``None``: the mean action)
        """
        out, attention = self.net(robots, regions)
        mean, log_std = out[0].chunk(2, dim=-1)  # (B, N, a) each
        actions, log_prob = squashed_gaussian(mean, log_std, noise)
        return actions.flatten(1), log_prob, attention[0]

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        # The rollout path: the same actions as forward_dair, without log-probabilities.
        robots, regions = self.tokens(obs)
        mean, log_std = self.net(robots, regions)[0][0].chunk(2, dim=-1)
        if deterministic:
            return th.tanh(mean).flatten(1)
        noise = self.noise(robots.shape[0], robots.device)
        return th.tanh(mean + noise * th.clamp(log_std, LOG_STD_MIN, LOG_STD_MAX).exp()).flatten(1)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self(observation, deterministic)

    def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        # Called by stable_baselines3.SAC.train(): refuse instead of training without per-agent entropy and DAIR.
        raise TypeError(WRONG_ALGORITHM)


class DairCritic(_DairNet):
    """``n_critics`` stacked copies of the per-agent soft Q-functions ``Q_i(s, a_i)`` (paper section 4.1).

    :param observation_space: entity Dict space
    :param action_space: joint ``Box(N * a)``
    :param features_extractor: :class:`EntityExtractor`
    :param features_dim: unused (SB3 interface)
    :param net_kwargs: keyword arguments of :class:`~sb3_dair.dair.networks.EntityAttentionNet`
    :param n_critics: number of twin critics
    :param normalize_images: unused (SB3 interface)
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: EntityExtractor,
        features_dim: int,
        net_kwargs: dict[str, Any],
        n_critics: int = 2,
        normalize_images: bool = True,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor, features_dim, net_kwargs, normalize_images
        )
        layout = self.layout
        self.n_critics = n_critics
        self.net = EntityAttentionNet(
            layout.n_robots,
            layout.robot_dim,
            layout.region_dim,
            1,
            own_extra_dim=self.agent_action_dim,
            n_copies=n_critics,
            **net_kwargs,
        )

    def forward_dair(self, obs: PyTorchObs, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Q-values and attention of every critic copy.

        :param actions: joint actions ``(B, N * a)``
        :return: Q-values ``(n_critics, B, N)`` and attention ``(n_critics, B, N, N + M)``
        """
        return self.q_values(*self.tokens(obs), actions)

    def q_values(self, robots: th.Tensor, regions: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Q-values and attention from entity tokens (see :meth:`forward_dair`).

        :param robots: robot tokens ``(B, N, robot_dim)`` (from :meth:`tokens`)
        :param regions: region tokens ``(B, M, region_dim)``
        :param actions: joint actions ``(B, N * a)``
        """
        own_actions = actions.reshape(actions.shape[0], self.n_agents, self.agent_action_dim)
        q, attention = self.net(robots, regions, own_actions)
        return q.squeeze(-1), attention

    def forward(self, obs: PyTorchObs, actions: th.Tensor) -> th.Tensor:  # type: ignore[override]
        """Q-values ``(n_critics, B, N)``."""
        return self.forward_dair(obs, actions)[0]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "n_critics": self.n_critics}


class DairPolicy(BasePolicy):
    """Entity-attention policy of DAIR (paper section 4.1): per-agent actors and twin critics ``Q_i(s, a_i)``.

    Train it with :class:`sb3_dair.SAC` (stock ``stable_baselines3.SAC`` raises a ``TypeError`` on its first update).
    ``N`` (agents) and the entity widths are read from the observation space; the networks do not depend on ``M``.

    :param observation_space: Dict space following :class:`bimanual_gym.layout.EntityLayout`
    :param action_space: joint ``Box(N * a)``; agent ``i`` owns ``[i * a, (i + 1) * a)``
    :param lr_schedule: learning rate schedule
    :param embed_dim: width of the entity encodings ``f_ij`` (paper: 512)
    :param attention_dim: width ``d_q`` of queries and keys (default: ``embed_dim``)
    :param head_dim: hidden width of the output MLP ``h_i`` (default: ``embed_dim``)
    :param share_encoders: share the entity encoders and ``W_q``/``W_k`` across agents (``g_i``/``h_i`` never shared)
    :param activation_fn: activation class
    :param compile_attention: fuse the attention's elementwise part with ``torch.compile`` (see
        :class:`~sb3_dair.dair.networks.EntityAttentionNet`; opt-in: a one-off compilation of 20-30 s)
    :param n_critics: number of twin critics
    :param optimizer_class: optimizer class
    :param optimizer_kwargs: optimizer keyword arguments; Adam and AdamW get ``fused=True`` unless ``fused`` or
        ``foreach`` is given (one kernel for all parameters, the same update)
    :param features_extractor_class: token extractor (default :class:`EntityExtractor`)
    :param features_extractor_kwargs: its keyword arguments
    :param normalize_images: unused (SB3 interface)
    :param use_sde: not supported, must be ``False``
    """

    actor: DairActor
    critic: DairCritic
    critic_target: DairCritic
    #: the networks :meth:`make_actor` / :meth:`make_critic` build (subclasses with other networks set their own)
    actor_class: ClassVar[type[BasePolicy]] = DairActor
    critic_class: ClassVar[type[BaseModel]] = DairCritic
    #: whether ``SAC(compile="auto")`` compiles this policy's gradient step: it pays where the step is dominated by
    #: the attention's elementwise passes, which compiling fuses (1.36x at the CPU preset, docs/performance.md)
    compiled_step_pays: ClassVar[bool] = True

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        embed_dim: int = 512,
        attention_dim: int | None = None,
        head_dim: int | None = None,
        share_encoders: bool = False,
        activation_fn: type[nn.Module] = nn.ReLU,
        compile_attention: bool = False,
        n_critics: int = 2,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        features_extractor_class: type[BaseFeaturesExtractor] = EntityExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        use_sde: bool = False,
    ) -> None:
        if use_sde:
            raise ValueError("DairPolicy does not support gSDE (use_sde=True)")
        check_network_widths(embed_dim=embed_dim, attention_dim=attention_dim, head_dim=head_dim)
        optimizer_kwargs = dict(optimizer_kwargs or {})
        if optimizer_class in (th.optim.Adam, th.optim.AdamW) and not {"fused", "foreach"} & optimizer_kwargs.keys():
            # One kernel over all parameters instead of a loop of small ops per tensor (the same update).
            optimizer_kwargs["fused"] = True
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class,
            features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            squash_output=True,
            normalize_images=normalize_images,
        )
        self.layout = EntityLayout.from_space(observation_space)
        agent_action_dim(action_space, self.layout.n_robots)
        self.net_kwargs = dict(
            embed_dim=embed_dim,
            attention_dim=attention_dim,
            head_dim=head_dim,
            share_encoders=share_encoders,
            activation_fn=activation_fn,
            compile_attention=compile_attention,
        )
        base = dict(observation_space=observation_space, action_space=action_space, net_kwargs=self.net_kwargs)
        self.actor_kwargs = dict(base, normalize_images=normalize_images)
        self.critic_kwargs = dict(base, normalize_images=normalize_images, n_critics=n_critics)
        self.n_critics = n_critics
        self._build(lr_schedule)

    def _build(self, lr_schedule: Schedule) -> None:
        """Actor, twin critics and their target, each with its own (parameter-free) extractor, and the optimisers
        (built in SB3's ``SACPolicy`` order, so that a seed gives the same initial weights)."""
        self.actor = self.make_actor()
        self.actor.optimizer = self.optimizer_class(self.actor.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic = self.make_critic()
        self.critic_target = self.make_critic()
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic.optimizer = self.optimizer_class(
            self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
        self.critic_target.set_training_mode(False)  # target networks stay in eval mode

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self.actor(observation, deterministic)

    @property
    def tokens_are_shared(self) -> bool:
        """Whether actor, critics and target critics turn an observation into the same tokens (parameter-free
        extractors of one class and configuration), so that a gradient step extracts each batch once."""
        extractors = (self.actor.features_extractor, self.critic.features_extractor)
        return not any(True for extractor in extractors for _ in extractor.parameters())

    @property
    def n_agents(self) -> int:
        return self.layout.n_robots

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> DairActor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return self.actor_class(**actor_kwargs).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> DairCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return self.critic_class(**critic_kwargs).to(self.device)

    def network_kwargs(self) -> dict[str, Any]:
        """The constructor arguments that shape the networks (saved with the model)."""
        return dict(self.net_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = BasePolicy._get_constructor_parameters(self)
        data.update(
            lr_schedule=self._dummy_schedule,
            n_critics=self.n_critics,
            optimizer_class=self.optimizer_class,
            optimizer_kwargs=self.optimizer_kwargs,
            features_extractor_class=self.features_extractor_class,
            features_extractor_kwargs=self.features_extractor_kwargs,
            **self.network_kwargs(),
        )
        return data

    def reset_noise(self, batch_size: int = 1) -> None:
        raise ValueError("DairPolicy does not support gSDE")

    def set_training_mode(self, mode: bool) -> None:
        # predict() calls this on every rollout step, and walking every submodule costs as much as the action itself.
        if mode != self.training or self.actor.training != mode or self.critic.training != mode:
            self.actor.set_training_mode(mode)
            self.critic.set_training_mode(mode)
            self.training = mode

    @th.no_grad()
    def get_attention(
        self,
        observation: dict[str, np.ndarray] | dict[str, th.Tensor],
        network: str = "actor",
        actions: np.ndarray | th.Tensor | None = None,
    ) -> np.ndarray:
        """Attention probabilities ``alpha`` of the actor or of the critics for a batch of observations.

        :param observation: a (batched or single) observation dict
        :param network: ``"actor"``, or ``"critic"`` (every twin critic)
        :param actions: joint actions for the critic's own encoders, in ``[-1, 1]`` (default: the actor's deterministic
            actions)
        :return: ``(B, N, N + M)`` for the actor, ``(n_critics, B, N, N + M)`` for the critic; column ``j`` is entity
            ``j`` (robots first, then regions in observation order); every row sums to 1
        """
        obs, _ = self.obs_to_tensor(observation)
        if network == "actor":
            return self.actor.forward_dair(obs, deterministic=True)[2].cpu().numpy()
        if network != "critic":
            raise ValueError(f"network must be 'actor' or 'critic', got {network!r}")
        if actions is None:
            actions_t = self.actor(obs, deterministic=True)
        else:
            actions_t = th.as_tensor(np.asarray(actions), dtype=th.float32, device=self.device)
            actions_t = actions_t.reshape(-1, self.action_space.shape[0])
        return self.critic.forward_dair(obs, actions_t)[1].cpu().numpy()
