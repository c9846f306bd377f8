"""The PettingZoo view of every task passes PettingZoo's own API tests and reports each robot's part."""

import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

import bimanual_gym
from bimanual_gym import ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pettingzoo_api(env_id):
    # 12 cycles run past the 5-step episodes, so the end of an episode and a reset are checked too
    with warnings.catch_warnings():
        warnings.filterwarnings("error", module="pettingzoo")
        # the entity observation is a Dict by design (PettingZoo's checks expect a Box or Discrete)
        warnings.filterwarnings("ignore", message="Observation is not a NumPy array")
        warnings.filterwarnings("ignore", message="Observation space for each agent probably should be")
        parallel_api_test(bimanual_gym.parallel_env(env_id, max_episode_steps=5), num_cycles=12)
        api_test(parallel_to_aec(bimanual_gym.parallel_env(env_id, max_episode_steps=5)), num_cycles=12)


def test_agents_slices_rewards_and_infos():
    env = bimanual_gym.parallel_env("BimanualPointRearrange-v0", n_robots=3, n_objects=2, max_episode_steps=4)
    observations, infos = env.reset(seed=0)
    assert env.agents == ["robot_0", "robot_1", "robot_2"]
    assert set(observations["robot_2"]) == set(bimanual_gym.OBSERVATION_KEYS)
    assert observations["robot_0"]["robots"].shape == (3, 4)
    assert all(env.action_space(agent).shape == (2,) for agent in env.agents)
    inner = env.env.unwrapped
    start = inner.robots[1].end_effector_position()[:2]
    for step in range(4):
        actions = {agent: np.zeros(2, dtype=np.float32) for agent in env.agents}
        actions["robot_1"] = np.array([1.0, 0.0], dtype=np.float32)  # only robot 1's slice moves robot 1
        observations, rewards, terminations, truncations, infos = env.step(actions)
        assert len(set(rewards.values())) == 1  # the shared reward
        assert not any(terminations.values()) and all(truncations.values()) == (step == 3)
    assert env.agents == []
    assert inner.robots[1].end_effector_position()[0] > start[0] + 0.05
    for index, agent in enumerate(["robot_0", "robot_1", "robot_2"]):
        assert infos[agent]["interacting"] == bool(inner.contacts.read(inner.data)[1][index])
        assert infos[agent]["gripper_region_contact"].shape == (2,) and infos[agent]["robot_contact"].shape == (3,)
    assert env.state().shape == (int(sum(np.prod(space.shape) for space in env.observation_space("robot_0").values())),)


def test_bad_actions_and_ids_raise():
    env = bimanual_gym.parallel_env("BimanualPointRearrange-v0", n_objects=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="one action for each of"):
        env.step({"robot_0": np.zeros(2)})
    with pytest.raises(ValueError, match="must have shape"):
        env.step({"robot_0": np.zeros(3), "robot_1": np.zeros(2)})
    with pytest.raises(ValueError, match="agent must be one of"):
        env.action_space("robot_7")
    with pytest.raises(ValueError, match="env_id must be one of"):
        bimanual_gym.parallel_env("CartPole-v1")
