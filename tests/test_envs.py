"""Every registered bimanual_gym task against the Gymnasium, SB3 and HER contracts."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import bimanual_gym
from bimanual_gym import ENV_IDS, EntityLayout
from bimanual_gym.registration import OBJECT_COUNT_IDS

# (env_id, n_objects): tasks with a fixed set of regions (an object and a door, a bar's two ends) have n_objects None
CASES = [(env_id, n) for env_id in ENV_IDS for n in ((1, 3) if env_id in OBJECT_COUNT_IDS else (None,))]


def make(env_id, n_objects, **kwargs):
    if n_objects is not None:
        kwargs["n_objects"] = n_objects
    return gym.make(env_id, **kwargs)


def n_regions(n_objects):
    return 2 if n_objects is None else n_objects


def rollout(env, seed, steps):
    observation, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [observation]
    for _ in range(steps):
        observation, reward, _, _, info = env.step(env.action_space.sample())
        trace.append((observation, reward, info))
    return trace


def test_ids_registered():
    assert set(ENV_IDS) >= {"BimanualRearrange-v0", "BimanualStackTower-v0", "BimanualPointRearrange-v0"}
    assert gym.make("bimanual_gym:BimanualPointRearrange-v0").unwrapped.layout.n_robots == 2


@pytest.mark.parametrize(("env_id", "n_objects"), CASES)
def test_check_env(env_id, n_objects):
    env = make(env_id, n_objects)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)


@pytest.mark.parametrize(("env_id", "n_objects"), CASES)
def test_entity_layout_and_spaces(env_id, n_objects):
    env = make(env_id, n_objects)
    layout = EntityLayout.from_space(env.observation_space)
    assert layout.n_robots == 2 and layout.n_regions == n_regions(n_objects)
    per_arm = 2 if "Point" in env_id else 4
    assert env.action_space.shape == (2 * per_arm,)
    assert env.action_space.low.min() == -1 and env.action_space.high.max() == 1
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    tokens = layout.region_tokens(observation)
    assert tokens.shape == (n_regions(n_objects), layout.region_dim)
    np.testing.assert_array_equal(tokens[:, -layout.goal_dim :].ravel(), observation["desired_goal"])


@pytest.mark.parametrize(("env_id", "n_objects"), CASES)
def test_random_rollout_finite_and_length(env_id, n_objects):
    env = make(env_id, n_objects)
    observation, _ = env.reset(seed=1)
    steps, truncated = 0, False
    while not truncated:
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        assert not terminated
        assert all(np.all(np.isfinite(v)) for v in observation.values()) and np.isfinite(reward)
    assert steps == (100 if n_objects is None else 50 * n_objects)
    assert set(info) >= {"is_success", "goal_reached", "interacting", "gripper_distance", "grippers_in_contact"}
    assert info["gripper_region_contact"].shape == (2, n_regions(n_objects))


@pytest.mark.parametrize(("env_id", "n_objects"), CASES)
def test_seed_determinism(env_id, n_objects):
    first, second = rollout(make(env_id, n_objects), 3, 20), rollout(make(env_id, n_objects), 3, 20)
    other = rollout(make(env_id, n_objects), 4, 20)
    for key in first[0]:
        np.testing.assert_array_equal(first[0][key], second[0][key])
    for (obs_a, reward_a, _), (obs_b, reward_b, _) in zip(first[1:], second[1:], strict=True):
        assert reward_a == reward_b
        for key in obs_a:
            np.testing.assert_array_equal(obs_a[key], obs_b[key])
    assert not np.array_equal(first[0]["desired_goal"], other[0]["desired_goal"])


@pytest.mark.parametrize("reward_type", ["sparse", "informative", "dense"])
@pytest.mark.parametrize(("env_id", "n_objects"), CASES)
def test_batch_compute_reward_equals_step_reward(env_id, n_objects, reward_type):
    env = make(env_id, n_objects, reward_type=reward_type, collision_penalty=0.5)
    trace = rollout(env, 0, 30)
    achieved = np.stack([obs["achieved_goal"] for obs, _, _ in trace[1:]])
    desired = np.stack([obs["desired_goal"] for obs, _, _ in trace[1:]])
    infos = np.array([info for _, _, info in trace[1:]], dtype=object)
    rewards = np.array([reward for _, reward, _ in trace[1:]])
    batch = env.unwrapped.compute_reward(achieved, desired, infos)
    assert batch.shape == (len(trace) - 1,)
    np.testing.assert_allclose(batch, rewards)
    # relabelled goals: the reward follows the goals it is given
    relabelled = env.unwrapped.compute_reward(achieved, achieved, infos)
    top = {"sparse": 1.0, "informative": float(n_regions(n_objects)), "dense": 0.0}[reward_type]
    np.testing.assert_allclose(relabelled, top - 0.5 * np.array([i["grippers_in_contact"] for i in infos]))


def test_reward_values_follow_the_paper():
    env = make("BimanualPointRearrange-v0", 2, reward_type="informative").unwrapped
    goal = np.array([0.0, 0.0, 0.2, 0.2])
    one_reached = np.array([0.01, 0.0, 0.5, 0.5])
    assert env.compute_reward(one_reached, goal, {}) == 1.0
    assert env.compute_reward(goal, goal, {}) == 2.0
    sparse = make("BimanualPointRearrange-v0", 2).unwrapped
    assert sparse.compute_reward(one_reached, goal, {}) == 0.0 and sparse.compute_reward(goal, goal, {}) == 1.0


def test_collision_penalty_needs_info():
    env = make("BimanualPointRearrange-v0", 1, collision_penalty=1.0).unwrapped
    empty_infos = np.array([{}, {}], dtype=object)  # what HerReplayBuffer passes without copy_info_dict
    with pytest.raises(ValueError, match="copy_info_dict=True"):
        env.compute_reward(np.zeros((2, 2)), np.zeros((2, 2)), empty_infos)
    assert np.all(make("BimanualPointRearrange-v0", 1).unwrapped.compute_reward(
        np.zeros((2, 2)), np.zeros((2, 2)), empty_infos) == 1.0)  # fmt: skip


def test_her_replay_buffer_with_collision_penalty():
    from stable_baselines3 import SAC, HerReplayBuffer

    env = make("BimanualPointRearrange-v0", 1, collision_penalty=1.0)
    kwargs = dict(replay_buffer_class=HerReplayBuffer, learning_starts=40, batch_size=16, train_freq=20,
                  policy_kwargs=dict(net_arch=[16]))  # fmt: skip
    with pytest.raises(ValueError, match="copy_info_dict"):
        SAC("MultiInputPolicy", env, replay_buffer_kwargs=dict(n_sampled_goal=4), **kwargs).learn(120)
    SAC("MultiInputPolicy", env, replay_buffer_kwargs=dict(copy_info_dict=True), **kwargs).learn(120)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(reward_type="shaped"), "reward_type must be one of"),
        (dict(n_objects=0), "n_objects must be an integer >= 1"),
        (dict(n_objects=19), "n_objects must be at most 18"),
        (dict(collision_penalty=-1.0), "collision_penalty"),
        (dict(distance_threshold=0.0), "distance_threshold"),
        (dict(max_episode_steps=0), "max_episode_steps"),
        (dict(steps_per_object=0), "steps_per_object must be an integer >= 1"),
        (dict(render_mode="window"), "render_mode"),
        (dict(scene_kwargs=dict(object_radius=-0.1)), "object_radius"),
        (dict(scene_kwargs=dict(gripper_init_offset=0.2)), "gripper start squares .* inside the walls"),
        (dict(scene_kwargs=dict(gripper_init_offset=0.1, gripper_init_size=0.3)), "gripper start squares"),
        (dict(scene_kwargs=dict(gripper_init_size=1.2, gripper_init_offset=0.3)), r"gripper_init_size .* in \[0, 1\]"),
    ],
)
def test_bad_arguments_raise_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("BimanualPointRearrange-v0", **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(n_objects=2.5), "n_objects must be an integer"),
        (dict(collision_penalty="0.1"), r"collision_penalty must be a finite number >= 0, got '0.1' \(str\)"),
        (dict(scene_kwargs=dict(object_radius=True)), "object_radius"),
    ],
)
def test_values_of_the_wrong_type_raise_type_errors(kwargs, match):
    with pytest.raises(TypeError, match=match):
        gym.make("BimanualPointRearrange-v0", **kwargs)


def test_stack_tower_arguments():
    with pytest.raises(ValueError, match="n_towers must be <= n_objects"):
        gym.make("BimanualStackTower-v0", n_objects=1, n_towers=2)
    with pytest.raises(ValueError, match="goal_height_range"):
        gym.make("BimanualStackTower-v0", goal_height_range=(0.3, 0.1))


@pytest.mark.parametrize("action", [np.zeros(3), np.full(4, np.nan), np.array([0, 0, np.inf, 0])])
def test_bad_actions_raise(action):
    env = make("BimanualPointRearrange-v0", 1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must"):
        env.unwrapped.step(action)


def test_stack_tower_goals_form_towers():
    env = make("BimanualStackTower-v0", 4, n_towers=2).unwrapped
    env.reset(seed=0)
    goals = env.task.goals
    half = env.scene.block_half_size
    for tower in (0, 1):
        column = goals[tower::2]
        np.testing.assert_allclose(column[:, :2], column[:1, :2].repeat(len(column), 0))
        np.testing.assert_allclose(np.diff(column[:, 2]), 2 * half)
    assert np.linalg.norm(goals[0, :2] - goals[1, :2]) > 2 * half
    single = make("BimanualStackTower-v0", 1).unwrapped
    heights = [single.reset(seed=s)[0]["desired_goal"][2] - single.scene.resting_height() for s in range(20)]
    assert min(heights) >= 0.0 and max(heights) <= 0.3 and max(heights) - min(heights) > 0.05


def test_reset_sampling_follows_the_appendix():
    env = make("BimanualRearrange-v0", 8).unwrapped
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        objects = observation["achieved_goal"].reshape(-1, 3)
        goals = observation["desired_goal"].reshape(-1, 3)
        for points in (objects, goals):
            assert np.all(np.linalg.norm(points[:, :2], axis=1) <= 0.2 + 1e-6)
            gaps = np.linalg.norm(points[:, None, :2] - points[None, :, :2], axis=-1) + np.eye(len(points))
            assert gaps.min() >= env.scene.min_object_separation - 1e-6
        for index, robot in enumerate(env.robots):
            grip = robot.end_effector_position()
            centre = env.scene.gripper_start_centre(index)
            assert np.all(np.abs(grip[:2] - centre[:2]) <= 0.2 + 0.01), grip
            assert abs(grip[2] - centre[2]) < 0.01


def test_episode_length_scales_with_objects():
    env = gym.make("BimanualPointRearrange-v0", n_objects=3, steps_per_object=30).unwrapped
    assert env.max_episode_steps == 90
    assert gym.make("BimanualRearrange-v0", n_objects=2).unwrapped.max_episode_steps == 100  # paper: 50 per object


@pytest.mark.parametrize("env_id", ["BimanualPointRearrange-v0", "BimanualPointPushDoor-v0"])
def test_mass_points_start_inside_the_walls(env_id):
    env = gym.make(env_id).unwrapped
    limit = env.scene.table_size / 2 - env.scene.point_radius
    for seed in range(30):
        observation, _ = env.reset(seed=seed)
        positions = observation["robots"][:, :2]
        assert np.all(np.abs(positions) <= limit + 1e-3), positions
        for index, position in enumerate(positions):  # in its own start square
            centre = env.scene.gripper_start_centre(index)
            assert np.all(np.abs(position - centre) <= env.scene.gripper_init_size / 2 + 1e-3), (index, position)


def test_render_rgb_array():
    env = make("BimanualPointRearrange-v0", 2, render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_layout_rejects_foreign_spaces():
    with pytest.raises(ValueError, match="exactly the keys"):
        EntityLayout.from_space(gym.spaces.Box(-1, 1, (3,)))
    assert bimanual_gym.OBSERVATION_KEYS == ("robots", "regions", "achieved_goal", "desired_goal")


def episode_length(env, limit=1000):
    env.reset(seed=0)
    for step in range(1, limit + 1):
        if env.step(env.action_space.sample())[3]:
            return step
    raise AssertionError("the episode never ended")


@pytest.mark.parametrize("max_episode_steps", [7, 130])
def test_gym_make_max_episode_steps_in_both_directions(max_episode_steps):
    # shorter and longer than the task's 100 steps: gym.make's argument decides, and the spec and the env say so
    env = gym.make("BimanualPointRearrange-v0", max_episode_steps=max_episode_steps)
    assert env.spec.max_episode_steps == env.unwrapped.max_episode_steps == max_episode_steps
    assert episode_length(env) == max_episode_steps


def test_registered_length_follows_the_task():
    env = gym.make("BimanualPointRearrange-v0", n_objects=3, steps_per_object=4)
    assert env.spec.max_episode_steps == env.unwrapped.max_episode_steps == 12
    assert episode_length(env) == 12
    assert episode_length(gym.make(env.spec)) == 12  # a spec round trip keeps the length
    shorter = gym.make("BimanualPointRearrange-v0", n_objects=3, steps_per_object=4, max_episode_steps=5)
    assert episode_length(shorter) == 5


def test_env_never_truncates_itself():
    env = gym.make("BimanualPointRearrange-v0", n_objects=1, steps_per_object=2).unwrapped
    env.reset(seed=0)
    assert not any(env.step(env.action_space.sample())[3] for _ in range(5))  # the TimeLimit of gym.make does it


@pytest.mark.parametrize(("env_id", "n_objects"), [(env_id, None) for env_id in ENV_IDS])
def test_envs_pickle_and_deepcopy(env_id, n_objects):
    import copy
    import pickle

    import cloudpickle

    env = make(env_id, n_objects)
    env.reset(seed=5)
    env.action_space.seed(5)
    actions = [env.action_space.sample() for _ in range(3)]
    copies = [pickle.loads(pickle.dumps(env)), cloudpickle.loads(cloudpickle.dumps(env)), copy.deepcopy(env)]
    for action in actions:
        observation, reward, _, _, info = env.step(action)
        for clone in copies:  # each copy continues exactly where the original was, on its own MuJoCo data
            clone_observation, clone_reward, _, _, clone_info = clone.step(action)
            assert clone_reward == reward and clone_info["is_success"] == info["is_success"]
            for key in observation:
                np.testing.assert_array_equal(clone_observation[key], observation[key])
    assert copies[0].unwrapped.data is not env.unwrapped.data


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_scenes_state_their_capabilities_and_own_the_regions(env_id):
    env = gym.make(env_id).unwrapped
    capabilities = env.scene.capabilities
    assert env.scene.goal_dim == env.layout.goal_dim == (2 if capabilities.planar else 3)
    assert all(region.planar == capabilities.planar for region in env.regions)
    # One list of regions, the scene's: the task's and the env's are read-only views of it, in goal order.
    assert env.task.regions == env.scene.regions == tuple(env.regions)
    assert len(env.scene.goal_mocap_ids) == len(env.regions)
    with pytest.raises(AttributeError):
        env.task.regions = ()


def test_task_reset_places_objects_and_closes_panels():
    env = gym.make("BimanualPointPushDoor-v0").unwrapped
    env.reset(seed=0)
    task, panel, data = env.task, env.task.panel, env.data
    data.qpos[panel.qpos_adr], data.qvel[panel.dof_adr] = panel.travel, 1.0  # held open and moving
    task.reset(np.random.default_rng(3))
    assert task.object.placeable and not panel.placeable
    assert panel.opening() == 0.0 and data.qvel[panel.dof_adr] == 0.0
    starts, goals = task.sample(np.random.default_rng(3))  # the same draws as the reset's
    np.testing.assert_array_equal(data.qpos[task.object.qpos_adr], starts[0])
    np.testing.assert_array_equal(task.goals, goals)
    with pytest.raises(NotImplementedError, match="not placeable"):
        panel.set_position(starts[0])


def run_python(code):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)


def test_import_is_light_and_quiet():
    # the observation contract and the registration load no physics engine; making a Fetch env prints nothing
    result = run_python(
        "import sys\n"
        "import bimanual_gym.layout\n"
        "assert 'mujoco' not in sys.modules, 'bimanual_gym.layout imported mujoco'\n"
        "import bimanual_gym\n"
        "assert 'mujoco' not in sys.modules and 'gymnasium_robotics' not in sys.modules\n"
        "import gymnasium as gym\n"
        "gym.make('BimanualRearrange-v0').reset(seed=0)\n"
        "assert 'gymnasium_robotics' not in sys.modules\n"
        "print(bimanual_gym.BimanualEnv.__name__)\n"
    )
    assert result.stdout.strip() == "BimanualEnv" and result.stderr == ""
