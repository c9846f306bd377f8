"""The MLP baselines of the study: the per-agent SAC+MLP policy, and the same input normalisation for every method."""

import gymnasium as gym
import numpy as np
import pytest
import stable_baselines3 as sb3
import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.env_util import make_vec_env

import bimanual_gym  # noqa: F401  (registers the envs)
from bimanual_gym.configs import point_rearrange_kwargs
from sb3_dair import SAC
from sb3_dair.common import StackedLinear
from sb3_dair.evaluation import load_model, read_model_data
from sb3_dair.mlp import PerAgentMlpPolicy, ScaledCombinedExtractor
from sb3_dair.study.methods import build_model
from sb3_dair.study.schema import METHOD_FIELDS, TRAINING_DEFAULTS, Method

ENV_ID = "BimanualPointRearrange-v0"
SCALE = 10.0


def make_env(n_objects=2):
    return gym.make(ENV_ID, **point_rearrange_kwargs(n_objects))


def per_agent_model(env, **kwargs):
    return SAC(
        PerAgentMlpPolicy,
        env,
        learning_starts=100,
        batch_size=32,
        buffer_size=2_000,
        replay_buffer_class=HerReplayBuffer,
        policy_kwargs=dict(net_arch=[32, 32], features_extractor_kwargs=dict(input_scale=SCALE)),
        seed=0,
        **kwargs,
    )


def test_per_agent_sac_mlp_learns_with_per_agent_temperatures(tmp_path):
    env = make_env()
    model = per_agent_model(env)
    assert isinstance(model.policy.actor.features_extractor, ScaledCombinedExtractor)
    before = model.log_ent_coef.detach().clone()
    model.learn(300)
    values = model.logger.name_to_value
    n_agents = model.policy.n_agents
    assert model.log_ent_coef.shape == (n_agents,) and not th.equal(model.log_ent_coef.detach(), before)
    assert th.equal(model.target_entropies, th.full((n_agents,), -float(model.policy.actor.agent_action_dim)))
    for key in ("ent_coef", "actor_loss", "critic_loss"):
        assert all(f"train/{key}_{i}" in values for i in range(n_agents)), key
    # No attention, so no DAIR term is computed or logged
    assert not any(key.startswith("train/dair") for key in values)
    with pytest.raises(ValueError, match="no attention"):
        model.get_attention(env.reset(seed=0)[0])

    model.save(tmp_path / "model")
    loaded = SAC.load(tmp_path / "model", env=env)
    observation, _ = env.reset(seed=3)
    np.testing.assert_allclose(
        model.predict(observation, deterministic=True)[0], loaded.predict(observation, deterministic=True)[0]
    )
    # evaluate recognises the policy, and refuses another disc count (a fixed-input MLP) with a clear error
    model_data = read_model_data(tmp_path / "model.zip")
    assert model_data["algo"] == "per_agent_sac"
    assert load_model(tmp_path / "model", env)[1] == "per_agent_sac"
    with pytest.raises(ValueError, match="Only DAIR models run on another object count"):
        load_model(tmp_path / "model", make_env(n_objects=3))


def test_stock_sac_refuses_the_per_agent_policy():
    model = sb3.SAC(PerAgentMlpPolicy, make_env(), learning_starts=10, batch_size=8, buffer_size=100)
    with pytest.raises(TypeError, match=r"sb3_dair\.SAC"):
        model.learn(20)


def _stacked_layers(module):
    return [m for m in module.modules() if isinstance(m, StackedLinear)]


def test_each_agent_output_reaches_only_its_own_weights():
    env = make_env()
    policy = per_agent_model(env).policy
    obs, _ = policy.obs_to_tensor({k: np.stack([v, v * 0.5]) for k, v in env.reset(seed=0)[0].items()})
    n, a = policy.n_agents, policy.actor.agent_action_dim
    for agent in range(n):
        policy.actor.zero_grad()
        actions, log_prob, attention = policy.actor.forward_dair(obs, deterministic=True)
        assert attention is None and log_prob.shape == (2, n)
        actions[:, agent * a : (agent + 1) * a].sum().backward()
        for layer in _stacked_layers(policy.actor):
            grad = layer.weight.grad
            assert grad[agent].abs().sum() > 0
            assert all(grad[j].abs().sum() == 0 for j in range(n) if j != agent)
    actions = th.as_tensor(env.action_space.sample()[None].repeat(2, 0))
    k = policy.critic.n_critics
    q, attention = policy.critic.forward_dair(obs, actions)
    assert attention is None and q.shape == (k, 2, n)
    for copy in range(k):
        for agent in range(n):
            policy.critic.zero_grad()
            policy.critic(obs, actions)[copy, :, agent].sum().backward()
            for layer in _stacked_layers(policy.critic):
                head = copy * n + agent
                assert layer.weight.grad[head].abs().sum() > 0
                assert all(layer.weight.grad[j].abs().sum() == 0 for j in range(k * n) if j != head)
    # Q_i(s, a_i): agent i's critic does not see the other agents' actions
    other = actions.clone()
    other[:, a:] = -other[:, a:]
    with th.no_grad():
        th.testing.assert_close(policy.critic(obs, actions)[:, :, 0], policy.critic(obs, other)[:, :, 0])


MADDPG_DEFAULTS = {key: default for key, (_, default) in METHOD_FIELDS["maddpg"].items()}
STUDY_METHODS = {
    "dair": Method("dair", "dair", {"dair_coef": 0.05, "embed_dim": 16, "share_encoders": False}, {}),
    "attention": Method("attention", "dair", {"dair_coef": 0.0, "embed_dim": 16, "share_encoders": False}, {}),
    "sac_mlp": Method("sac_mlp", "sac", {"net_arch": [16]}, {}),
    "per_agent_sac_mlp": Method("per_agent_sac_mlp", "per_agent_sac", {"net_arch": [16]}, {}),
    "maddpg": Method("maddpg", "maddpg", {**MADDPG_DEFAULTS, "net_arch": [16]}, {}),
}


def _first_layer_input(network, call):
    """The input of the first layer with weights of ``network`` during ``call()``."""
    layer = next(m for m in network.modules() if isinstance(getattr(m, "weight", None), th.nn.Parameter))
    captured = []
    handle = layer.register_forward_pre_hook(lambda module, args: captured.append(args[0].detach()))
    try:
        with th.no_grad():
            call()
    finally:
        handle.remove()
    return captured[0]


@pytest.mark.parametrize("name", list(STUDY_METHODS))
def test_every_method_first_layer_sees_inputs_times_the_scale(name):
    env = make_vec_env(ENV_ID, n_envs=1, env_kwargs=point_rearrange_kwargs(2))
    training = {**TRAINING_DEFAULTS, "buffer_size": 500}
    model = build_model(STUDY_METHODS[name], training, SCALE, env, seed=0)
    raw = env.reset()
    raw = {key: np.concatenate([value, 0.5 * value]) for key, value in raw.items()}  # a batch of 2
    obs, _ = model.policy.obs_to_tensor(raw)
    batch = 2
    if STUDY_METHODS[name].algo == "dair":  # the own encoder of robot i sees robot i's state
        expected = SCALE * th.as_tensor(raw["robots"]).transpose(0, 1)  # (N, B, robot_dim)
    else:  # the MLPs see the whole flattened state
        flat = [th.as_tensor(raw[key]).reshape(batch, -1) for key in model.observation_space.spaces]
        expected = SCALE * th.cat(flat, dim=1)[None]  # (1, B, D)
    width = expected.shape[-1]
    actions = th.as_tensor(np.stack([env.action_space.sample() for _ in range(batch)]))
    for network, call in (
        (model.policy.actor, lambda: model.policy.actor(obs)),
        (model.policy.critic, lambda: model.policy.critic(obs, actions)),
    ):
        seen = _first_layer_input(network, call)
        seen = seen.reshape(-1, batch, seen.shape[-1])[..., :width]
        # stacked heads (agents x twin critics) each see the expected input
        th.testing.assert_close(seen, expected.repeat(seen.shape[0] // expected.shape[0], 1, 1))
    # The env's goals stay metric (HER recomputes rewards from them): nothing outside the networks is scaled
    assert np.abs(raw["desired_goal"]).max() < 0.5


def test_scaled_extractor_refuses_a_bad_scale():
    space = make_env().observation_space
    for bad in (0.0, -1.0, float("nan"), True, "10"):
        with pytest.raises(ValueError, match="input_scale must be a finite number > 0"):
            ScaledCombinedExtractor(space, input_scale=bad)
