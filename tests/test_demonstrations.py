"""Scripted demonstrations in the replay buffer: the scripted controller's real episodes, stored as SB3 stores its own
transitions, counted in the env steps, and refused where they cannot be run."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

from bimanual_gym.configs import config_kwargs
from bimanual_gym.scripted import make_controller
from sb3_dair import SAC, DairPolicy
from sb3_dair.common.demonstrations import add_scripted_demonstrations

ENV_ID, ENV_KWARGS = config_kwargs("point_push_door")
N_ENVS, SEED = 2, 3


def door_model(env_id=ENV_ID, **kwargs):
    env = make_vec_env(env_id, n_envs=N_ENVS, seed=SEED, env_kwargs=ENV_KWARGS, **kwargs)
    return SAC(DairPolicy, env, replay_buffer_class=HerReplayBuffer, buffer_size=5_000, batch_size=32,
               learning_starts=0, policy_kwargs=dict(embed_dim=8), seed=SEED)  # fmt: skip


def scripted_successes(rounds):
    """The same episodes by hand: env ``i`` seeded ``SEED + i`` once, as make_vec_env does, then reset unseeded."""
    successes = 0
    for index in range(N_ENVS):
        env = gym.make(ENV_ID, **ENV_KWARGS)
        observation, _ = env.reset(seed=SEED + index)
        for _ in range(rounds):
            controller, truncated = make_controller(env.unwrapped, observation), False
            while not truncated:
                observation, _, _, truncated, info = env.step(controller(observation))
            successes += bool(info["is_success"])
            observation, _ = env.reset()
    return successes


def test_demonstrations_are_the_scripted_episodes_in_the_replay_buffer():
    model = door_model()
    added = add_scripted_demonstrations(model, 4)
    episode_steps = gym.make(ENV_ID, **ENV_KWARGS).spec.max_episode_steps  # the task's time limit
    assert added == {"episodes": 4, "env_steps": 4 * episode_steps, "successes": scripted_successes(2)}
    assert added["successes"] > 0  # the door is held open and the disc pushed through in some of them
    assert model.num_timesteps == 4 * episode_steps  # a budget counts them
    buffer = model.replay_buffer
    assert buffer.size() == 2 * episode_steps  # transitions per env
    # HER knows the episodes: each env's transitions form two whole episodes
    np.testing.assert_array_equal(buffer.ep_length[: buffer.size()], episode_steps)
    # the stored rewards are the env's own (informative reward: door open and disc on goal)
    stored = slice(0, buffer.size())
    achieved = buffer.next_observations["achieved_goal"][stored].reshape(-1, buffer.next_observations[
        "achieved_goal"].shape[-1])  # fmt: skip
    desired = buffer.observations["desired_goal"][stored].reshape(achieved.shape)
    env = model.get_env().envs[0].unwrapped
    rewards = env.compute_reward(achieved, desired, [{}] * len(achieved))
    np.testing.assert_allclose(buffer.rewards[stored].reshape(-1), rewards)
    assert buffer.rewards[stored].max() > 0
    # learning goes on from the next episode, in the same env steps count
    model.learn(2 * N_ENVS * 5, reset_num_timesteps=False)
    assert model.num_timesteps == 4 * episode_steps + 2 * N_ENVS * 5 and buffer.size() == 2 * episode_steps + 10


def test_demonstrations_refuse_what_they_cannot_run():
    model = door_model()
    with pytest.raises(ValueError, match=r"n_episodes must be a multiple of the env count 2, got 3"):
        add_scripted_demonstrations(model, 3)
    with pytest.raises(ValueError, match=r"n_episodes must be an integer >= 0, got -2"):
        add_scripted_demonstrations(model, -2)
    with pytest.raises(ValueError, match=r"n_episodes must be an integer >= 0, got True"):
        add_scripted_demonstrations(model, True)
    normalized = door_model()
    normalized.set_env(VecNormalize(normalized.get_env(), norm_reward=False))
    with pytest.raises(TypeError, match="do not support VecNormalize"):
        add_scripted_demonstrations(normalized, 2)
    # in the worker processes the env package is imported by the env ID's module prefix
    subprocess_model = door_model(f"bimanual_gym:{ENV_ID}", vec_env_cls=SubprocVecEnv)
    try:
        with pytest.raises(TypeError, match="need a DummyVecEnv"):
            add_scripted_demonstrations(subprocess_model, 2)
    finally:
        subprocess_model.get_env().close()
