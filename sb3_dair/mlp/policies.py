"""Per-agent SAC with MLP networks (the paper's section 3.1 framework without attention), for :class:`sb3_dair.SAC`.

Every robot ``i`` has its own MLP actor ``pi_i(a_i | s)`` over the full (flattened) state, its own twin critics
``Q_i(s, a_i)`` and, in :class:`sb3_dair.SAC`, its own temperature. This is one reading of the paper's "SAC with MLP"
baseline; the other, one joint actor and critic over all robots, is stock ``stable_baselines3.SAC("MultiInputPolicy")``.

The per-agent (and per-twin) weights are stacked and applied in one batched matmul per layer
(:class:`~sb3_dair.common.StackedLinear`), so no Python loop runs over agents or critics. Actor and critic
implement the contract :class:`sb3_dair.SAC` trains through: ``actor.forward_dair(obs) -> (actions (B, N * a),
log_prob (B, N), attention)`` and ``critic.forward_dair(obs, actions) -> (q (K, B, N), attention)``, with
``attention=None``: there is no attention, so there is no DAIR term.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from bimanual_gym.layout import EntityLayout
from sb3_dair.common.agents import agent_action_dim
from sb3_dair.common.distributions import agent_major_noise, squashed_gaussian
from sb3_dair.common.stacked import create_stacked_mlp
from sb3_dair.dair.policies import WRONG_ALGORITHM, DairPolicy
from sb3_dair.mlp.extractors import ScaledCombinedExtractor


class _PerAgentNet(BaseModel):
    """Common part of the per-agent MLP actor and critic: agents, action slices and the flattened, scaled state (a
    ``BaseModel``; the actor adds ``BasePolicy``)."""

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module] = nn.ReLU,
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
        self.n_agents = EntityLayout.from_space(observation_space).n_robots
        self.agent_action_dim = agent_action_dim(action_space, self.n_agents)
        self.features_dim = features_dim
        self.net_arch, self.activation_fn = list(net_arch), activation_fn

    def tokens(self, obs: PyTorchObs) -> tuple[th.Tensor]:
        """The network input of an observation batch: the flattened, scaled state ``(B, D)``, as a 1-tuple (the
        DAIR networks' input is ``(robots, regions)``; :class:`sb3_dair.SAC` passes either on unchanged)."""
        return (self.extract_features(obs, self.features_extractor),)  # type: ignore[return-value]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            features_extractor=self.features_extractor,
            features_dim=self.features_dim,
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
        )
        return data


class PerAgentMlpActor(_PerAgentNet, BasePolicy):
    """``N`` squashed-Gaussian MLP actors ``pi_i(a_i | s)``, each over the full state, with their own weights.

    :param observation_space: bimanual_gym Dict space
    :param action_space: joint ``Box(N * a)``; agent ``i`` owns ``[i * a, (i + 1) * a)``
    :param features_extractor: flattening extractor (:class:`~sb3_dair.mlp.ScaledCombinedExtractor`)
    :param features_dim: width ``D`` of the flattened state
    :param net_arch: hidden widths of every agent's MLP
    :param activation_fn: activation class
    :param normalize_images: unused (SB3 interface)
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor,
            features_dim,
            net_arch,
            activation_fn,
            normalize_images,
            squash_output=True,
        )
        out_dim = 2 * self.agent_action_dim
        self.net = create_stacked_mlp(self.n_agents, features_dim, out_dim, self.net_arch, activation_fn)

    def forward_dair(self, obs: PyTorchObs, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, None]:
        """Sample joint actions with per-agent log-probabilities.

        :return: actions ``(B, N * a)`` in ``[-1, 1]``, log-probabilities ``(B, N)``, ``None`` (no attention)
        """
        (features,) = self.tokens(obs)
        noise = None if deterministic else self.noise(features.shape[0], features.device)
        return self.sample(features, noise)

    def noise(self, batch_size: int, device: th.device | str) -> th.Tensor:
        """Standard normal noise ``(B, N, a)`` for :meth:`sample`."""
        return agent_major_noise(self.n_agents, batch_size, self.agent_action_dim, device)

    def sample(self, features: th.Tensor, noise: th.Tensor | None) -> tuple[th.Tensor, th.Tensor, None]:
        """Joint actions, per-agent log-probabilities and ``None`` (no attention) from the flattened state.

        :param features: the flattened state ``(B, D)`` (from :meth:`tokens`)
        :param noise: standard normal noise ``(B, N, a)`` (``None``: the mean action)
        """
        out = self.net(features)  # (N, B, 2a): a 2-D input is the same for every agent's MLP
        mean, log_std = out.transpose(0, 1).chunk(2, dim=-1)  # (B, N, a) each
        actions, log_prob = squashed_gaussian(mean, log_std, noise)
        return actions.flatten(1), log_prob, None

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self.forward_dair(obs, deterministic)[0]

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self(observation, deterministic)

    def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        # Called by stable_baselines3.SAC.train(): refuse instead of training with one joint temperature.
        raise TypeError(WRONG_ALGORITHM)


class PerAgentMlpCritic(_PerAgentNet):
    """``n_critics`` stacked copies of the per-agent MLP soft Q-functions ``Q_i(s, a_i)``.

    :param observation_space: bimanual_gym Dict space
    :param action_space: joint ``Box(N * a)``
    :param features_extractor: flattening extractor (:class:`~sb3_dair.mlp.ScaledCombinedExtractor`)
    :param features_dim: width ``D`` of the flattened state
    :param net_arch: hidden widths of every Q-function's MLP
    :param activation_fn: activation class
    :param n_critics: number of twin critics ``K``
    :param normalize_images: unused (SB3 interface)
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module] = nn.ReLU,
        n_critics: int = 2,
        normalize_images: bool = True,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor, features_dim, net_arch, activation_fn, normalize_images
        )
        self.n_critics = n_critics
        n_heads = n_critics * self.n_agents
        self.net = create_stacked_mlp(n_heads, features_dim + self.agent_action_dim, 1, self.net_arch, activation_fn)

    def forward_dair(self, obs: PyTorchObs, actions: th.Tensor) -> tuple[th.Tensor, None]:
        """Q-values of every critic copy.

        :param actions: joint actions ``(B, N * a)``
        :return: Q-values ``(n_critics, B, N)`` and ``None`` (no attention)
        """
        return self.q_values(*self.tokens(obs), actions)

    def q_values(self, features: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, None]:
        """Q-values ``(n_critics, B, N)`` and ``None`` (no attention) from the flattened state ``(B, D)``."""
        batch, n, k = features.shape[0], self.n_agents, self.n_critics
        own_actions = actions.reshape(batch, n, self.agent_action_dim).transpose(0, 1)  # (N, B, a)
        inputs = th.cat([features.unsqueeze(0).expand(n, -1, -1), own_actions], dim=-1)  # (N, B, D + a)
        q = self.net(inputs.unsqueeze(0).expand(k, -1, -1, -1).reshape(k * n, batch, -1))  # (K * N, B, 1)
        return q.reshape(k, n, batch).transpose(1, 2), None

    def forward(self, obs: PyTorchObs, actions: th.Tensor) -> th.Tensor:  # type: ignore[override]
        """Q-values ``(n_critics, B, N)``."""
        return self.forward_dair(obs, actions)[0]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "n_critics": self.n_critics}


class PerAgentMlpPolicy(DairPolicy):
    """Per-agent MLP actors and twin critics ``Q_i(s, a_i)`` for :class:`sb3_dair.SAC` (paper section 3.1).

    A :class:`~sb3_dair.DairPolicy` in its training contract (per-agent log-probabilities, temperatures and
    Q-targets), with MLPs over the full flattened state instead of entity attention. It has no attention, so
    ``dair_coef`` has no effect and :meth:`get_attention` raises. The networks depend on the number of objects, so a
    model does not transfer across object counts.

    :param observation_space: bimanual_gym Dict space
    :param action_space: joint ``Box(N * a)``; agent ``i`` owns ``[i * a, (i + 1) * a)``
    :param lr_schedule: learning rate schedule
    :param net_arch: hidden widths of every actor and every Q-function
    :param activation_fn: activation class
    :param n_critics: number of twin critics
    :param optimizer_class: optimizer class
    :param optimizer_kwargs: optimizer keyword arguments, e.g. ``dict(fused=True)``
    :param features_extractor_class: flattening extractor (default :class:`~sb3_dair.mlp.ScaledCombinedExtractor`)
    :param features_extractor_kwargs: its keyword arguments, e.g. ``dict(input_scale=10.0)``
    :param normalize_images: unused (SB3 interface)
    :param use_sde: not supported, must be ``False``
    """

    actor: PerAgentMlpActor  # type: ignore[assignment]
    critic: PerAgentMlpCritic  # type: ignore[assignment]
    critic_target: PerAgentMlpCritic  # type: ignore[assignment]
    actor_class = PerAgentMlpActor
    critic_class = PerAgentMlpCritic
    # Its step is matmuls at the CPU's fp32 peak, with little around them to fuse: compiled, it ran 0.82-0.90x as fast
    # as eager (docs/performance.md), so "auto" leaves it eager; compile=True still compiles it.
    compiled_step_pays = False

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        n_critics: int = 2,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        features_extractor_class: type[BaseFeaturesExtractor] = ScaledCombinedExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        use_sde: bool = False,
    ) -> None:
        if use_sde:
            raise ValueError("PerAgentMlpPolicy does not support gSDE (use_sde=True)")
        net_arch = [256, 256] if net_arch is None else list(net_arch)
        if not net_arch or not all(isinstance(w, int) and not isinstance(w, bool) and w > 0 for w in net_arch):
            raise ValueError(f"net_arch must be a non-empty list of positive ints, got {net_arch!r}")
        # Skip DairPolicy.__init__ (attention networks); DairPolicy._build then calls make_actor / make_critic.
        BasePolicy.__init__(
            self,
            observation_space,
            action_space,
            features_extractor_class,
            features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs={} if optimizer_kwargs is None else optimizer_kwargs,
            squash_output=True,
            normalize_images=normalize_images,
        )
        self.layout = EntityLayout.from_space(observation_space)
        agent_action_dim(action_space, self.layout.n_robots)
        self.net_arch, self.activation_fn, self.n_critics = net_arch, activation_fn, n_critics
        features_dim = self.make_features_extractor().features_dim
        base = dict(
            observation_space=observation_space,
            action_space=action_space,
            features_dim=features_dim,
            net_arch=net_arch,
            activation_fn=activation_fn,
            normalize_images=normalize_images,
        )
        self.actor_kwargs, self.critic_kwargs = base, dict(base, n_critics=n_critics)
        self._build(lr_schedule)

    @property
    def n_agents(self) -> int:
        return self.layout.n_robots

    def network_kwargs(self) -> dict[str, Any]:
        return dict(net_arch=self.net_arch, activation_fn=self.activation_fn)

    def get_attention(self, *args: Any, **kwargs: Any) -> np.ndarray:
        raise ValueError("PerAgentMlpPolicy has no attention (only DAIR / Attention models have one)")
