"""Policies for MADDPG: one deterministic actor and one centralised critic per agent, batched into stacked weights."""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, CombinedExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.td3.policies import TD3Policy
from torch import nn

from bimanual_gym.layout import EntityLayout
from sb3_dair.common.agents import agent_action_dim
from sb3_dair.common.stacked import create_stacked_mlp


def infer_n_agents(observation_space: spaces.Space, action_space: spaces.Box, n_agents: int | None = None) -> int:
    """Number of agents: ``n_agents`` if given, else the number of robot rows of a bimanual_gym observation space.

    :param observation_space: the observation space of the env
    :param action_space: the joint action space; agent ``i`` owns the slice ``[i * a, (i + 1) * a)``
    :param n_agents: explicit number of agents (required for observation spaces other than the entity layout)
    :return: the number of agents, checked to divide the action dimension
    """
    if n_agents is None:
        if not isinstance(observation_space, spaces.Dict) or "robots" not in observation_space.spaces:
            raise ValueError(
                "MADDPG needs `n_agents` for observation spaces other than the bimanual_gym entity layout "
                f"(a Dict with a 'robots' key); got {observation_space}"
            )
        n_agents = EntityLayout.from_space(observation_space).n_robots
    agent_action_dim(action_space, n_agents)
    return n_agents


class MultiAgentActor(BasePolicy):
    """One deterministic MLP actor per agent; agent ``i`` maps the (flattened) state to its action slice.

    The actors' weights are stacked along a leading agent dimension (:class:`~sb3_dair.common.StackedLinear`), so
    agent ``i`` owns index ``i`` of every parameter tensor. The features extractor is shared by the agents; the default
    ones (flatten, ``CombinedExtractor`` on vectors) have no parameters.

    :param observation_space: Observation space
    :param action_space: Joint action space ``Box(-1, 1, (n_agents * a,))``
    :param net_arch: Hidden layer widths of each agent's actor
    :param features_extractor: Network to extract features (flattening by default)
    :param features_dim: Number of features
    :param n_agents: Number of agents
    :param activation_fn: Activation function
    :param normalize_images: Whether to normalize images or not, dividing by 255.0
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: nn.Module,
        features_dim: int,
        n_agents: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
    ):
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
            squash_output=True,
        )
        self.net_arch = net_arch
        self.features_dim = features_dim
        self.n_agents = n_agents
        self.activation_fn = activation_fn
        self.agent_action_dim = get_action_dim(self.action_space) // n_agents
        self.mu = create_stacked_mlp(
            n_agents, features_dim, self.agent_action_dim, net_arch, activation_fn, squash_output=True
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dict(
                net_arch=self.net_arch,
                features_dim=self.features_dim,
                n_agents=self.n_agents,
                activation_fn=self.activation_fn,
                features_extractor=self.features_extractor,
            )
        )
        return data

    def forward(self, obs: PyTorchObs) -> th.Tensor:
        """Joint action ``(B, n_agents * a)``, agent ``i``'s action in ``[i * a, (i + 1) * a)``."""
        features = self.extract_features(obs, self.features_extractor)
        actions = self.mu(features)  # (n_agents, B, a)
        return actions.transpose(0, 1).reshape(features.shape[0], -1)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        # The actors are deterministic: `deterministic` is ignored, as in TD3.
        return self(observation)


class MultiAgentCritic(BaseModel):
    """``n_critics`` centralised Q-networks per agent: ``Q_i^k(s, a_1, ..., a_N)``.

    :meth:`forward` evaluates every critic on one joint action and returns ``n_critics`` tensors of shape
    ``(B, n_agents)`` (column ``i`` is agent ``i``'s Q-value). :meth:`q1_forward` evaluates the first critic of every
    agent on a *different* joint action per agent, as the MADDPG actor update needs.

    :param observation_space: Observation space
    :param action_space: Joint action space
    :param net_arch: Hidden layer widths of each Q-network
    :param features_extractor: Network to extract features (flattening by default)
    :param features_dim: Number of features
    :param n_agents: Number of agents
    :param activation_fn: Activation function
    :param normalize_images: Whether to normalize images or not, dividing by 255.0
    :param n_critics: Number of critics per agent (2 for TD3-style clipped double Q-learning)
    :param share_features_extractor: Whether the features extractor is shared with the actor
        (then it is not trained by the critic loss)
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        n_agents: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 1,
        share_features_extractor: bool = False,
    ):
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
        )
        self.n_agents = n_agents
        self.n_critics = n_critics
        self.share_features_extractor = share_features_extractor
        input_dim = features_dim + get_action_dim(self.action_space)
        self.q_networks = nn.ModuleList(
            create_stacked_mlp(n_agents, input_dim, 1, net_arch, activation_fn) for _ in range(n_critics)
        )

    def _features(self, obs: th.Tensor) -> th.Tensor:
        with th.set_grad_enabled(not self.share_features_extractor):
            return self.extract_features(obs, self.features_extractor)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        """Q-values of the joint action ``(B, n_agents * a)``: ``n_critics`` tensors ``(B, n_agents)``."""
        qvalue_input = th.cat([self._features(obs), actions], dim=-1)
        return tuple(q_net(qvalue_input).squeeze(-1).transpose(0, 1) for q_net in self.q_networks)

    def q1_forward(self, obs: th.Tensor, agent_actions: th.Tensor) -> th.Tensor:
        """First critic of agent ``i`` on joint action ``agent_actions[i]``.

        :param obs: observation batch
        :param agent_actions: ``(n_agents, B, n_agents * a)``, one joint action per agent's critic
        :return: ``(B, n_agents)``
        """
        features = self._features(obs)
        features = features.unsqueeze(0).expand(self.n_agents, *features.shape)
        return self.q_networks[0](th.cat([features, agent_actions], dim=-1)).squeeze(-1).transpose(0, 1)


class MADDPGPolicy(TD3Policy):
    """Policy class (actors and centralised critics, with their targets) for MADDPG.

    Takes the arguments of :class:`stable_baselines3.td3.policies.TD3Policy`, plus:

    :param n_agents: number of agents; inferred from ``observation_space["robots"]`` for bimanual_gym envs
    """

    actor: MultiAgentActor
    actor_target: MultiAgentActor
    critic: MultiAgentCritic
    critic_target: MultiAgentCritic

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 1,
        share_features_extractor: bool = False,
        n_agents: int | None = None,
    ):
        # Set before TD3Policy.__init__, which builds the networks (a plain int is safe before nn.Module.__init__).
        self.n_agents = infer_n_agents(observation_space, action_space, n_agents)
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            # Lowe et al. (2017): two hidden layers of 64 units
            [64, 64] if net_arch is None else net_arch,
            activation_fn,
            features_extractor_class,
            features_extractor_kwargs,
            normalize_images,
            optimizer_class,
            optimizer_kwargs,
            n_critics,
            share_features_extractor,
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(n_agents=self.n_agents)
        return data

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentActor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return MultiAgentActor(n_agents=self.n_agents, **actor_kwargs).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return MultiAgentCritic(n_agents=self.n_agents, **critic_kwargs).to(self.device)


MlpPolicy = MADDPGPolicy


class MultiInputPolicy(MADDPGPolicy):
    """:class:`MADDPGPolicy` for Dict observation spaces (each key flattened and concatenated)."""

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        features_extractor_class: type[BaseFeaturesExtractor] = CombinedExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 1,
        share_features_extractor: bool = False,
        n_agents: int | None = None,
    ):
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch,
            activation_fn,
            features_extractor_class,
            features_extractor_kwargs,
            normalize_images,
            optimizer_class,
            optimizer_kwargs,
            n_critics,
            share_features_extractor,
            n_agents,
        )
