"""Tests of the MADDPG+MLP baseline (sb3_dair.maddpg)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_dair.common.testing import CooperativePointGoalEnv
from sb3_dair.maddpg import MADDPG
from sb3_dair.maddpg.policies import MultiAgentActor, MultiInputPolicy

TINY = dict(net_arch=[16, 16])


class BoxObsWrapper(gym.ObservationWrapper):
    """Flattens the Dict observation into a plain Box (for the ``n_agents`` path)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.observation_space = spaces.flatten_space(env.observation_space)

    def observation(self, observation):
        return spaces.flatten(self.env.observation_space, observation)


def make_model(**kwargs) -> MADDPG:
    options = dict(policy_kwargs=TINY, learning_starts=20, batch_size=16, buffer_size=1000, seed=0, device="cpu")
    options.update(kwargs)
    return MADDPG("MultiInputPolicy", CooperativePointGoalEnv(), **options)


def sample_batch(model: MADDPG, n: int = 8):
    model.learn(40)
    return model.replay_buffer.sample(n)


def test_shapes_and_action_slices():
    model = make_model()
    assert model.n_agents == 2
    actor = model.actor
    assert isinstance(actor, MultiAgentActor) and actor.agent_action_dim == 2
    obs, _ = CooperativePointGoalEnv().reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4,)
    batch = {k: th.as_tensor(np.stack([v] * 5)) for k, v in obs.items()}
    batch["desired_goal"] = th.randn(5, 2)
    with th.no_grad():
        joint = actor(batch)
        assert joint.shape == (5, 4)
        q_values = model.critic(batch, joint)
        assert len(q_values) == 1 and q_values[0].shape == (5, 2)
        # Perturbing agent 1's actor changes only agent 1's slice [2, 4)
        for param in actor.mu.parameters():
            param[1] += 0.5
        perturbed = actor(batch)
    assert th.equal(perturbed[:, :2], joint[:, :2])
    assert not th.allclose(perturbed[:, 2:], joint[:, 2:])


def test_twin_critics_shapes():
    model = make_model(policy_kwargs=dict(n_critics=2, **TINY), target_policy_noise=0.2, policy_delay=2)
    batch = sample_batch(model)
    q_values = model.critic(batch.observations, batch.actions)
    assert len(q_values) == 2 and all(q.shape == (8, 2) for q in q_values)
    model.train(gradient_steps=2, batch_size=8)


@pytest.mark.parametrize("other_actions", ["buffer", "current"])
def test_actor_gradient_reaches_only_own_parameters(other_actions):
    model = make_model(other_actions=other_actions)
    batch = sample_batch(model)
    losses = model.actor_losses(batch)
    assert losses.shape == (2,)
    params = list(model.actor.mu.parameters())
    for agent in range(2):
        grads = th.autograd.grad(losses[agent], params, retain_graph=True)
        for grad in grads:
            assert grad[agent].abs().sum() > 0
            assert th.all(grad[1 - agent] == 0)


def test_buffer_actions_used_for_other_agents():
    """With the default, agent i's critic sees the sampled actions of the other agents."""
    model = make_model()
    batch = sample_batch(model)
    captured = {}
    original = model.critic.q1_forward

    def spy(obs, agent_actions):
        captured["joint"] = agent_actions
        return original(obs, agent_actions)

    model.critic.q1_forward = spy
    model.actor_losses(batch)
    joint, policy_actions = captured["joint"], model.actor(batch.observations).detach()
    assert th.equal(joint[0, :, 2:], batch.actions[:, 2:]) and th.allclose(joint[0, :, :2], policy_actions[:, :2])
    assert th.equal(joint[1, :, :2], batch.actions[:, :2]) and th.allclose(joint[1, :, 2:], policy_actions[:, 2:])


def test_training_step_and_logging():
    model = make_model()
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(60)
    assert all(not th.equal(b, p) for b, p in zip(before, model.actor.parameters(), strict=True))
    assert {"train/actor_loss", "train/critic_loss"} <= set(model.logger.name_to_value)


def test_save_load_round_trip(tmp_path):
    model = make_model(policy_kwargs=dict(n_critics=2, **TINY))
    model.learn(60)
    env = CooperativePointGoalEnv()
    observations = [env.reset(seed=seed)[0] for seed in range(4)]
    expected = [model.predict(obs, deterministic=True)[0] for obs in observations]
    model.save(tmp_path / "maddpg")
    loaded = MADDPG.load(tmp_path / "maddpg", env=CooperativePointGoalEnv(), device="cpu")
    assert loaded.n_agents == 2 and loaded.other_actions == "buffer" and loaded.critic.n_critics == 2
    for obs, action in zip(observations, expected, strict=True):
        np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], action)
    loaded.learn(30, reset_num_timesteps=False)
    # Without an env, and the policy alone
    no_env = MADDPG.load(tmp_path / "maddpg", device="cpu")
    np.testing.assert_array_equal(no_env.predict(observations[0], deterministic=True)[0], expected[0])
    model.policy.save(tmp_path / "policy")
    policy = MultiInputPolicy.load(tmp_path / "policy", device="cpu")
    assert policy.n_agents == 2
    np.testing.assert_array_equal(policy.predict(observations[0], deterministic=True)[0], expected[0])


def test_her_multi_env_smoke():
    env = make_vec_env(CooperativePointGoalEnv, n_envs=2, seed=0)
    model = MADDPG(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
        policy_kwargs=TINY,
        learning_starts=40,
        batch_size=16,
        buffer_size=1000,
        seed=0,
        device="cpu",
    )
    model.learn(120)
    assert model.num_timesteps >= 120


def test_box_observations_need_n_agents():
    with pytest.raises(ValueError, match="n_agents"):
        MADDPG("MlpPolicy", BoxObsWrapper(CooperativePointGoalEnv()), policy_kwargs=TINY, device="cpu")
    with pytest.raises(ValueError, match="not a multiple of the 3 agents"):
        MADDPG("MlpPolicy", BoxObsWrapper(CooperativePointGoalEnv()), n_agents=3, policy_kwargs=TINY, device="cpu")
    model = MADDPG("MlpPolicy", BoxObsWrapper(CooperativePointGoalEnv()), n_agents=4, policy_kwargs=TINY, device="cpu")
    assert model.actor.agent_action_dim == 1
    model.learn(30)


def test_learns_tiny_point_task():
    """MADDPG + HER solves the two-agent point task (agent 0 moves x, agent 1 moves y)."""
    model = MADDPG(
        "MultiInputPolicy",
        CooperativePointGoalEnv(),
        replay_buffer_class=HerReplayBuffer,
        policy_kwargs=dict(net_arch=[64, 64]),
        learning_starts=200,
        batch_size=128,
        buffer_size=10_000,
        gamma=0.9,
        tau=0.05,
        exploration_noise_std=0.2,
        seed=1,
        device="cpu",
    )
    eval_env = CooperativePointGoalEnv()
    random_success = np.mean(
        [
            info["is_success"]
            for seed in range(30)
            for info in [_rollout(eval_env, seed, lambda obs: eval_env.action_space.sample())]
        ]
    )
    model.learn(2500)
    successes = [_rollout(eval_env, seed, lambda obs: model.predict(obs, deterministic=True)[0]) for seed in range(30)]
    success_rate = np.mean([info["is_success"] for info in successes])
    assert success_rate >= 0.8 > random_success + 0.3, (success_rate, random_success)
    assert evaluate_policy(model, eval_env, n_eval_episodes=5)[0] > -10


def _rollout(env: gym.Env, seed: int, act) -> dict:
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(act(obs))
        done = terminated or truncated
    return info


def _point_rearrange_registered() -> bool:
    try:
        import bimanual_gym  # noqa: F401
    except ImportError:
        return False
    return "BimanualPointRearrange-v0" in gym.registry


@pytest.mark.skipif(not _point_rearrange_registered(), reason="BimanualPointRearrange-v0 is not registered")
def test_point_rearrange_her_smoke(tmp_path):
    env = make_vec_env("BimanualPointRearrange-v0", n_envs=2, seed=0, env_kwargs=dict(n_objects=1))
    model = MADDPG(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        policy_kwargs=TINY,
        learning_starts=100,
        batch_size=16,
        buffer_size=1000,
        seed=0,
        device="cpu",
    )
    assert model.n_agents == env.observation_space["robots"].shape[0]
    model.learn(200)
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2, *env.action_space.shape)
    model.save(tmp_path / "maddpg")
    loaded = MADDPG.load(tmp_path / "maddpg", env=env, device="cpu")
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], action)
