"""Unit tests of the DAIR attention networks and the DAIR regulariser (paper eqs. 4-6)."""

import itertools

import numpy as np
import pytest
import torch as th

from sb3_dair import SAC, DairPolicy, EntityAttentionNet, dair_penalty
from sb3_dair.common.testing import FakeEntityGoalEnv
from sb3_dair.dair.policies import EntityExtractor


def make_net(share_encoders=False, n_agents=2, n_copies=1, own_extra_dim=0, seed=0):
    th.manual_seed(seed)
    return EntityAttentionNet(
        n_agents, 4, 6, 3, own_extra_dim=own_extra_dim, n_copies=n_copies, embed_dim=8, share_encoders=share_encoders
    )


def test_dair_penalty_matches_hand_computation():
    alpha = th.tensor([[[0.7, 0.1, 0.2, 0.0], [0.1, 0.1, 0.3, 0.5], [0.25, 0.25, 0.25, 0.25]]])  # (1, N=3, E=4)
    expected = np.zeros(3)
    a = alpha[0].numpy()
    for i, j in itertools.permutations(range(3), 2):
        expected[i] += float(np.dot(a[i], a[j])) ** 2
    np.testing.assert_allclose(dair_penalty(alpha)[0].numpy(), expected, rtol=1e-6)
    np.testing.assert_allclose(dair_penalty(alpha, detach_others=False)[0].numpy(), expected, rtol=1e-6)
    # Disjoint attention has zero penalty; identical one-hot attention has the maximal penalty 1 per pair.
    assert dair_penalty(th.eye(2, 4)[None]).abs().max() == 0
    np.testing.assert_allclose(dair_penalty(th.tensor([[[1.0, 0, 0], [1.0, 0, 0]]])).numpy(), [[1.0, 1.0]])


def test_dair_penalty_gradient_is_per_agent():
    alpha = th.tensor([[[0.6, 0.4], [0.3, 0.7]]], requires_grad=True)
    dair_penalty(alpha).sum().backward()
    # d/d alpha_i of <alpha_i, sg(alpha_j)>^2 = 2 <alpha_i, alpha_j> alpha_j
    dot = float(0.6 * 0.3 + 0.4 * 0.7)
    expected = np.array([[2 * dot * np.array([0.3, 0.7]), 2 * dot * np.array([0.6, 0.4])]])
    np.testing.assert_allclose(alpha.grad.numpy(), expected, rtol=1e-6)


@pytest.mark.parametrize("share_encoders", [False, True])
@pytest.mark.parametrize("n_regions", range(1, 9))
def test_shapes_and_rows_sum_to_one(share_encoders, n_regions):
    net = make_net(share_encoders, n_agents=2, n_copies=2, own_extra_dim=2)
    robots, regions, actions = th.randn(5, 2, 4), th.randn(5, n_regions, 6), th.randn(5, 2, 2)
    out, alpha = net(robots, regions, actions)
    assert out.shape == (2, 5, 2, 3)
    assert alpha.shape == (2, 5, 2, 2 + n_regions)
    th.testing.assert_close(alpha.sum(-1), th.ones(2, 5, 2))


@pytest.mark.parametrize("n_agents", [1, 3])
def test_other_agent_counts(n_agents):
    net = make_net(n_agents=n_agents)
    out, alpha = net(th.randn(4, n_agents, 4), th.randn(4, 2, 6))
    assert out.shape == (1, 4, n_agents, 3) and alpha.shape == (1, 4, n_agents, n_agents + 2)


def test_matches_per_agent_reference():
    """The batched network equals a per-agent loop written directly from the paper's equations."""
    net = make_net(n_agents=3)
    robots, regions = th.randn(4, 3, 4), th.randn(4, 2, 6)
    out, alpha = net(robots, regions)

    def mlp(m, s, x):  # one stack of a StackedMLP (activation after both layers)
        x = th.relu(x @ m.fc1.weight[s] + m.fc1.bias[s])
        return th.relu(x @ m.fc2.weight[s] + m.fc2.bias[s])

    for i in range(3):
        own = mlp(net.own_encoder, i, robots[:, i])
        tokens = [own if j == i else mlp(net.other_encoder, i, robots[:, j]) for j in range(3)]
        tokens += [mlp(net.region_encoder, i, regions[:, m]) for m in range(2)]
        tokens = th.stack(tokens, 1)  # (B, E, d), global order
        q = own @ net.w_q.weight[i] + net.w_q.bias[i]
        k = tokens @ net.w_k.weight[i]
        a = th.softmax((k @ q.unsqueeze(-1)).squeeze(-1) / np.sqrt(8), -1)
        v = (a.unsqueeze(-1) * tokens).sum(1)
        g = th.nn.functional.layer_norm(v @ net.g.weight[i] + net.g.bias[i], (8,))
        h_in = own + g * net.norm_weight[i] + net.norm_bias[i]
        h = th.relu(h_in @ net.h.fc1.weight[i] + net.h.fc1.bias[i]) @ net.h.fc2.weight[i] + net.h.fc2.bias[i]
        th.testing.assert_close(alpha[0, :, i], a)
        th.testing.assert_close(out[0, :, i], h)


@pytest.mark.parametrize("share_encoders", [False, True])
def test_permuting_regions_permutes_attention_and_keeps_actions(share_encoders):
    env = FakeEntityGoalEnv(n_agents=2, n_regions=4)
    model = SAC(DairPolicy, env, policy_kwargs=dict(embed_dim=8, share_encoders=share_encoders), learning_starts=10)
    obs = {k: np.stack([v] * 3) for k, v in env.observation_space.sample().items()}
    perm = np.array([2, 0, 3, 1])
    permuted = dict(obs)
    permuted["regions"] = obs["regions"][:, perm]
    for key in ("achieved_goal", "desired_goal"):
        permuted[key] = obs[key].reshape(3, 4, 2)[:, perm].reshape(3, 8)
    alpha, alpha_p = model.policy.get_attention(obs), model.policy.get_attention(permuted)
    np.testing.assert_allclose(alpha_p[..., 2:], alpha[..., 2:][..., perm], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(alpha_p[..., :2], alpha[..., :2], rtol=1e-5, atol=1e-6)
    actions, _ = model.predict(obs, deterministic=True)
    actions_p, _ = model.predict(permuted, deterministic=True)
    np.testing.assert_allclose(actions, actions_p, rtol=1e-5, atol=1e-6)
    critic_alpha = model.policy.get_attention(obs, network="critic")
    assert critic_alpha.shape == (2, 3, 2, 6)
    np.testing.assert_allclose(critic_alpha.sum(-1), 1.0, rtol=1e-5)


@pytest.mark.parametrize("dair_coef", [0.0, 0.05])
@pytest.mark.parametrize("share_encoders", [False, True])
def test_dair_gradients(dair_coef, share_encoders):
    net = make_net(share_encoders)
    _, alpha = net(th.randn(16, 2, 4), th.randn(16, 3, 6))
    (dair_coef * dair_penalty(alpha).mean(0).sum()).backward()
    reaching = ["own_encoder", "other_encoder", "region_encoder", "w_q", "w_k"]
    for name, param in net.named_parameters():
        grad = th.zeros(()) if param.grad is None else param.grad.abs().sum()
        if dair_coef == 0 or not any(name.startswith(r) for r in reaching):
            assert grad == 0, name  # g and h do not influence the attention
        else:
            assert grad > 0, name


def test_extractor_tokens_and_input_scale():
    env = FakeEntityGoalEnv(n_regions=3)
    obs = {k: th.as_tensor(np.stack([v] * 2)) for k, v in env.observation_space.sample().items()}
    robots, regions = EntityExtractor(env.observation_space)(obs)
    th.testing.assert_close(robots, obs["robots"])
    goal_dim = env.layout.goal_dim
    th.testing.assert_close(regions[:, :, :goal_dim], obs["achieved_goal"].reshape(2, 3, goal_dim))
    th.testing.assert_close(regions[:, :, -goal_dim:], obs["desired_goal"].reshape(2, 3, goal_dim))
    scaled_robots, scaled_regions = EntityExtractor(env.observation_space, input_scale=10.0)(obs)
    th.testing.assert_close(scaled_robots, 10 * robots)
    th.testing.assert_close(scaled_regions, 10 * regions)
    assert EntityExtractor(env.observation_space, input_scale=np.float32(10)).input_scale == 10.0
    for bad in (0.0, -1.0, float("nan"), "10", True):
        with pytest.raises(ValueError, match="input_scale"):
            EntityExtractor(env.observation_space, input_scale=bad)
