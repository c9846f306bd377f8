"""The batched DAIR gradient step computes the paper's losses and gradients (checked against ``reference_dair``)."""

import numpy as np
import pytest
import torch as th
from reference_dair import reference_losses, reference_network
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

from sb3_dair import SAC, DairPolicy
from sb3_dair.common.testing import FakeEntityGoalEnv

TOLERANCE = dict(rtol=1e-5, atol=1e-5)


def random_batch(env: FakeEntityGoalEnv, batch_size: int, generator: np.random.Generator) -> DictReplayBufferSamples:
    def observations():
        return {
            key: th.as_tensor(generator.uniform(-0.5, 0.5, (batch_size, *space.shape)), dtype=th.float32)
            for key, space in env.observation_space.spaces.items()
        }

    actions = th.as_tensor(generator.uniform(-1, 1, (batch_size, env.action_space.shape[0])), dtype=th.float32)
    rewards = -th.as_tensor(generator.uniform(size=(batch_size, 1)) < 0.7, dtype=th.float32)
    dones = th.as_tensor(generator.uniform(size=(batch_size, 1)) < 0.1, dtype=th.float32)
    return DictReplayBufferSamples(observations(), actions, observations(), dones, rewards)


def make_model(n_regions: int, share_encoders: bool, dair_coef: float) -> SAC:
    env = FakeEntityGoalEnv(n_agents=2, n_regions=n_regions)
    model = SAC(
        DairPolicy,
        env,
        dair_coef=dair_coef,
        ent_coef="auto_0.3",
        learning_starts=0,
        buffer_size=100,
        seed=3,
        policy_kwargs=dict(embed_dim=16, share_encoders=share_encoders, features_extractor_kwargs=dict(input_scale=3)),
    )
    # The optimisers leave the weights as they are (_gradient_step does not touch the learning rates), so the actor
    # loss sees the same critic as the critic loss.
    for optimizer in (model.actor.optimizer, model.critic.optimizer, model.ent_coef_optimizer):
        for group in optimizer.param_groups:
            group["lr"] = 0.0
    return model


def grads(module: th.nn.Module) -> list[th.Tensor]:
    return [p.grad if p.grad is not None else th.zeros_like(p) for p in module.parameters()]


@pytest.mark.parametrize("dair_coef", [0.0, 0.05])
@pytest.mark.parametrize("n_regions", [1, 3])
@pytest.mark.parametrize("share_encoders", [False, True])
def test_gradient_step_matches_reference(dair_coef, n_regions, share_encoders):
    check_step_against_reference(make_model(n_regions, share_encoders, dair_coef), n_regions)


def check_step_against_reference(model: SAC, n_regions: int) -> None:
    """One ``_gradient_step`` of ``model`` gives the reference implementation's losses and gradients."""
    env = FakeEntityGoalEnv(n_agents=2, n_regions=n_regions)
    batch = random_batch(env, 64, np.random.default_rng(n_regions))
    policy = model.policy

    # The fast step draws the policy noise of the batch, then of the next observations, from torch's generator.
    th.manual_seed(7)
    logged = model._gradient_step(batch)
    th.manual_seed(7)
    noise = policy.actor.noise(64, "cpu")
    next_noise = policy.actor.noise(64, "cpu")

    ref = reference_losses(model, batch, noise, next_noise)
    ent_coef, ent_coef_loss, actor_loss, critic_loss, dair_actor, dair_critic = (
        logged[key] for key in ("ent_coef", "ent_coef_loss", "actor_loss", "critic_loss", "dair_actor", "dair_critic")
    )
    th.testing.assert_close(ent_coef, model.log_ent_coef.detach().exp(), **TOLERANCE)
    th.testing.assert_close(ent_coef_loss, ref["ent_coef_loss"], **TOLERANCE)
    th.testing.assert_close(actor_loss, ref["actor_loss"], **TOLERANCE)
    th.testing.assert_close(critic_loss, ref["critic_loss"], **TOLERANCE)
    th.testing.assert_close(dair_actor, ref["dair_actor"], **TOLERANCE)
    th.testing.assert_close(dair_critic, ref["dair_critic"] / 2, **TOLERANCE)  # logged per critic copy
    assert dair_actor.min() > 0 and dair_critic.min() > 0  # the DAIR terms are not trivially zero

    def check(objective, module, name):
        expected = th.autograd.grad(objective, list(module.parameters()), allow_unused=True, retain_graph=True)
        for (param_name, _), got, want in zip(module.named_parameters(), grads(module), expected, strict=True):
            want = th.zeros_like(got) if want is None else want
            th.testing.assert_close(got, want, **TOLERANCE, msg=lambda m, p=param_name: f"{name}.{p}: {m}")

    check(ref["critic_objective"], policy.critic, "critic")
    check(ref["actor_objective"], policy.actor, "actor")
    (expected_ent,) = th.autograd.grad(ref["ent_objective"], [model.log_ent_coef])
    th.testing.assert_close(model.log_ent_coef.grad, expected_ent, **TOLERANCE)


@pytest.mark.parametrize("n_agents", [1, 3])
def test_network_matches_reference_for_other_agent_counts(n_agents):
    env = FakeEntityGoalEnv(n_agents=n_agents, n_regions=2)
    model = SAC(DairPolicy, env, policy_kwargs=dict(embed_dim=8), learning_starts=0, buffer_size=100, seed=0)
    robots, regions = th.randn(5, n_agents, 4), th.randn(5, 2, 6)
    actions = th.rand(5, n_agents, 2) * 2 - 1
    for net, extra in ((model.policy.actor.net, None), (model.policy.critic.net, actions)):
        out, attention = net(robots, regions, extra)
        ref_out, ref_attention = reference_network(net, robots, regions, extra)
        th.testing.assert_close(out, ref_out, **TOLERANCE)
        th.testing.assert_close(attention, ref_attention, **TOLERANCE)


def test_compiled_attention_matches_eager():
    env = FakeEntityGoalEnv(n_agents=2, n_regions=2)
    model = SAC(DairPolicy, env, policy_kwargs=dict(embed_dim=8), learning_starts=0, buffer_size=100, seed=0)
    net = model.policy.actor.net
    robots, regions = th.randn(40, 2, 4, requires_grad=True), th.randn(40, 2, 6)
    out, attention = net(robots, regions)
    (out.sum() + attention.square().sum()).backward()
    eager_grad = robots.grad.clone()
    robots.grad = None
    net.compile_attention = True
    compiled_out, compiled_attention = net(robots, regions)
    (compiled_out.sum() + compiled_attention.square().sum()).backward()
    th.testing.assert_close(compiled_out, out, **TOLERANCE)
    th.testing.assert_close(compiled_attention, attention, **TOLERANCE)
    th.testing.assert_close(robots.grad, eager_grad, **TOLERANCE)
