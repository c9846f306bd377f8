"""Three and four mass points around one table: spaces, start squares, contacts, metrics and DAIR training."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from bimanual_gym import EntityLayout
from bimanual_gym.metrics import episode_metrics

ENV_ID = "BimanualPointRearrange-v0"


@pytest.mark.parametrize("n_robots", [3, 4])
def test_spaces_and_start_squares(n_robots):
    env = gym.make(ENV_ID, n_robots=n_robots, n_objects=2)
    check_env(env.unwrapped, skip_render_check=True)
    layout = EntityLayout.from_space(env.observation_space)
    assert (layout.n_robots, layout.n_regions) == (n_robots, 2) and env.action_space.shape == (2 * n_robots,)
    scene = env.unwrapped.scene
    wall = scene.table_size / 2 - scene.point_radius
    for seed in range(20):
        observation, info = env.reset(seed=seed)
        points = observation["robots"][:, :2]
        assert np.all(np.abs(points) <= wall + 1e-6)
        for index, point in enumerate(points):  # in its own square: robots 2 and 3 at the short ends
            centre, size = scene.gripper_start_centre(index), scene.gripper_start_size(index)
            assert np.all(np.abs(point - centre) <= size / 2 + 1e-6), (index, point)
        gaps = np.linalg.norm(points[:, None] - points[None], axis=-1) + np.eye(n_robots)
        assert gaps.min() >= 2 * scene.point_radius  # no two points start overlapping
        assert info["robot_contact"].shape == (n_robots, n_robots) and not info["robots_in_contact"]
    assert scene.gripper_start_centre(2)[0] < -0.3 and scene.gripper_start_centre(3)[0] > 0.3  # the -x and +x ends


def test_robot_pair_contacts():
    env = gym.make(ENV_ID, n_robots=4, n_objects=1).unwrapped
    env.reset(seed=0)
    robot0 = env.robots[0].end_effector_position()[:2]
    env.robots[2].place(robot0 + np.array([0.045, 0.0]))  # 4.5 cm apart: the 2.5 cm spheres overlap
    mujoco.mj_forward(env.model, env.data)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    expected = np.zeros((4, 4), dtype=bool)
    expected[0, 2] = expected[2, 0] = True
    np.testing.assert_array_equal(info["robot_contact"], expected)
    assert info["robots_in_contact"] and info["grippers_in_contact"]
    assert info["gripper_distance"] < 2 * env.scene.point_radius  # the closest pair of the six


def test_metrics_for_three_robots():
    env = gym.make(ENV_ID, n_robots=3, n_objects=2, max_episode_steps=60)
    env.reset(seed=1)
    infos, truncated = [], False
    while not truncated:
        _, _, _, truncated, info = env.step(env.action_space.sample())
        infos.append(info)
    metrics = episode_metrics(infos)
    assert metrics.length == 60 and 0.0 <= metrics.conflict_rate <= 1.0
    # domination for N robots: the most active robot's share of all robots' manipulating steps
    touches = np.sum([info["interacting"] for info in infos], axis=0)
    assert touches.shape == (3,)
    if touches.sum():
        assert metrics.domination == pytest.approx(touches.max() / touches.sum())
    synthetic = [
        {"interacting": np.array(flags), "is_success": 0.0, "gripper_distance": distance, "robots_in_contact": False}
        for flags, distance in (([1, 0, 0], 0.5), ([1, 1, 0], 0.05), ([0, 0, 1], 0.5), ([1, 0, 0], 0.5))
    ]
    synthetic_metrics = episode_metrics(synthetic)
    assert synthetic_metrics.domination == 3 / 5 and synthetic_metrics.conflict_rate == 0.25


def test_fetch_scenes_keep_two_robots():
    with pytest.raises(ValueError, match=r"n_robots must be an integer in \[2, 2\].*Fetch"):
        gym.make("BimanualRearrange-v0", n_robots=3)
    with pytest.raises(ValueError, match=r"n_robots must be an integer in \[2, 4\]"):
        gym.make(ENV_ID, n_robots=5)
    with pytest.raises(ValueError, match="n_robots"):
        gym.make(ENV_ID, n_robots=2.0)


@pytest.mark.parametrize("dair_coef", [0.05, 0.0])  # DAIR and its attention-only ablation
def test_dair_trains_on_three_robots(dair_coef):
    from stable_baselines3 import HerReplayBuffer

    from sb3_dair import SAC, DairPolicy

    env = gym.make(ENV_ID, n_robots=3, n_objects=2, max_episode_steps=25)
    model = SAC(
        DairPolicy, env, replay_buffer_class=HerReplayBuffer, learning_starts=100, batch_size=16, buffer_size=1000,
        policy_kwargs=dict(embed_dim=8, head_dim=8), dair_coef=dair_coef, seed=0,
    )  # fmt: skip
    model.learn(200)
    assert model.num_timesteps == 200
    observation, _ = env.reset(seed=0)
    attention = model.get_attention({key: value[None] for key, value in observation.items()})
    assert attention.shape == (1, 3, 3 + 2)
    np.testing.assert_allclose(attention.sum(-1), 1.0, rtol=1e-5)
    action, _ = model.predict(observation, deterministic=True)
    assert action.shape == (6,)
