"""Bad-input battery over every registered env: each bad constructor value or action raises a ``TypeError`` or
``ValueError`` naming the parameter; each good value constructs and steps.

Property-based (hypothesis) over the numeric ranges, with few examples: bad values fail before the scene is compiled,
so they are cheap; good values build a scene, so they are drawn sparingly.
"""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from bimanual_gym import ENV_IDS
from bimanual_gym.registration import OBJECT_COUNT_IDS

FETCH_IDS = [env_id for env_id in ENV_IDS if "Point" not in env_id]
POINT_IDS = [env_id for env_id in ENV_IDS if "Point" in env_id]
SLIDER_IDS = ["BimanualOpenBoxPlace-v0", "BimanualPushDoor-v0", "BimanualPointPushDoor-v0"]
FEW = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# Good values build a scene (~0.5 s for Fetch): two examples, and no shrinking (it would build dozens more)
ONE_GOOD = settings(max_examples=2, deadline=None, phases=[Phase.explicit, Phase.generate],
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip

NOT_NUMBERS = st.one_of(st.text(max_size=4), st.booleans(), st.none(), st.just([0.1]), st.just("0.1"))
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def outside(low: float | None, high: float | None, low_open: bool = False, high_open: bool = False):
    """Finite floats outside the range, NaN, infinities and values of other types."""
    parts = [NON_FINITE, NOT_NUMBERS]
    if low is not None:
        parts.append(st.floats(max_value=low, exclude_max=not low_open, allow_nan=False, allow_infinity=False))
    if high is not None:
        parts.append(st.floats(min_value=high, exclude_min=not high_open, allow_nan=False, allow_infinity=False))
    return st.one_of(parts)


def not_counts(minimum: int = 1, maximum: int | None = None):
    parts = [st.integers(max_value=minimum - 1), st.floats(allow_nan=True), NOT_NUMBERS]
    if maximum is not None:
        parts.append(st.integers(min_value=maximum + 1, max_value=10**6))
    return st.one_of(parts)


def env_class(env_id):
    # Not gym.make: it keeps max_episode_steps for its own TimeLimit wrapper instead of passing it to the env.
    return load_env_creator(gym.spec(env_id).entry_point)


def check_raises(env_id, name, **kwargs):
    with pytest.raises((TypeError, ValueError)) as raised:
        env_class(env_id)(**kwargs)
    assert name in str(raised.value), (name, kwargs, raised.value)


def make_and_step(env_id, steps=3, **kwargs):
    env = env_class(env_id)(**kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(steps):
        observation, reward, *_ = env.step(env.action_space.sample())
        assert all(np.all(np.isfinite(v)) for v in observation.values()) and np.isfinite(reward)
    return env


# -- bad values ------------------------------------------------------------------------------------------------------

ENV_RANGES = {  # BimanualEnv arguments, every task: name -> bad-value strategy
    "collision_penalty": outside(0.0, None),
    "distance_threshold": outside(0.0, None, low_open=True),
    "max_episode_steps": not_counts().filter(lambda value: value is not None),  # None: the task's length
    "width": not_counts(),
    "height": not_counts(),
}
SCENE_RANGES = {  # scene_kwargs, every task (default 1 x 0.7 m table)
    "gripper_init_size": outside(0.0, 1.0),
    "gripper_init_offset": outside(0.0, 0.35),
    "object_radius": outside(0.0, 0.315),  # the widest limit of the two scenes (point: 0.35 - 0.035 m)
}
TASK_RANGES = {  # per-task constructor arguments
    **{env_id: {"n_objects": not_counts(1, 14), "steps_per_object": not_counts()} for env_id in OBJECT_COUNT_IDS},
    **{
        env_id: {"stiffness": outside(0.0, None, low_open=True), "damping": outside(0.0, None, low_open=True)}
        for env_id in SLIDER_IDS
    },
    "BimanualAdjustBar-v0": {"mass": outside(0.0, None, low_open=True), "length": outside(0.12, 1.0, low_open=True)},
}
TASK_RANGES["BimanualPointRearrange-v0"]["n_objects"] = not_counts(1, 18)  # 7 cm discs pack denser than 5 cm blocks
TASK_RANGES["BimanualStackTower-v0"]["n_towers"] = not_counts(1, 2)  # at most n_objects (2 by default)

BAD_CASES = (
    [(env_id, name, None) for env_id in ENV_IDS for name in ENV_RANGES]
    + [(env_id, name, "scene_kwargs") for env_id in ENV_IDS for name in SCENE_RANGES]
    + [(env_id, name, None) for env_id, ranges in TASK_RANGES.items() for name in ranges]
)


@pytest.mark.parametrize(("env_id", "name", "group"), BAD_CASES)
def test_bad_constructor_values_name_the_parameter(env_id, name, group):
    ranges = SCENE_RANGES if group else ENV_RANGES if name in ENV_RANGES else TASK_RANGES[env_id]
    strategy = ranges[name]

    @FEW
    @given(value=strategy)
    def check(value):
        kwargs = {"scene_kwargs": {name: value}} if group else {name: value}
        check_raises(env_id, name, **kwargs)

    check()


@pytest.mark.parametrize("env_id", FETCH_IDS)
@FEW
@given(height=outside(0.0, 0.3))
def test_fetch_gripper_start_height_is_reachable(env_id, height):
    check_raises(env_id, "gripper_init_height", scene_kwargs={"gripper_init_height": height})


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_point_scenes_refuse_what_does_not_apply_or_fit(env_id):
    check_raises(env_id, "gripper_init_height", scene_kwargs={"gripper_init_height": 0.1})
    check_raises(env_id, "inside the walls", scene_kwargs={"gripper_init_size": 0.35})
    check_raises(env_id, "table_size", scene_kwargs={"table_size": (1.0,)})
    check_raises(env_id, "table_size[1]", scene_kwargs={"table_size": (1.0, -0.7)})


@pytest.mark.parametrize(
    ("env_id", "kwargs", "name"),
    [
        ("BimanualRearrange-v0", {"n_objects": 100}, "n_objects must be at most 14"),
        ("BimanualStackTower-v0", {"n_objects": 3, "n_towers": 4}, "n_towers must be <= n_objects"),
        ("BimanualStackTower-v0", {"n_objects": 13, "n_towers": 2}, "n_objects + n_towers"),
        ("BimanualStackTower-v0", {"goal_height_range": (0.3, 0.1)}, "goal_height_range"),
        ("BimanualStackTower-v0", {"goal_height_range": (math.nan, 0.1)}, "goal_height_range[0]"),
        ("BimanualStackTower-v0", {"goal_height_range": 0.2}, "goal_height_range"),
        ("BimanualRearrange-v0", {"scene_kwargs": {"gripper_init_offset": 0.1}}, "start squares overlap"),
        ("BimanualPointRearrange-v0", {"reward_type": 3}, "reward_type"),
        ("BimanualPointRearrange-v0", {"render_mode": "window"}, "render_mode"),
    ],
)
def test_bad_combinations_name_the_parameter(env_id, kwargs, name):
    check_raises(env_id, name, **kwargs)


# -- good values -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", ENV_IDS)
@ONE_GOOD
@given(
    collision_penalty=st.floats(0.0, 10.0),
    distance_threshold=st.floats(0.001, 0.2),
    max_episode_steps=st.integers(1, 500),
)
def test_good_env_values_construct_and_step(env_id, collision_penalty, distance_threshold, max_episode_steps):
    env = make_and_step(env_id, collision_penalty=collision_penalty, distance_threshold=distance_threshold,
                        max_episode_steps=max_episode_steps)  # fmt: skip
    assert env.collision_penalty == collision_penalty and env.max_episode_steps == max_episode_steps


@pytest.mark.parametrize("env_id", ["BimanualRearrange-v0", "BimanualPushDoor-v0"])
@ONE_GOOD
@given(
    size=st.floats(0.15, 0.5),
    offset=st.floats(0.25, 0.35),  # squares apart (offset >= size / 2) and clear of the door knob near the centre
    height=st.floats(0.05, 0.3),
    radius=st.floats(0.1, 0.31),
)
def test_good_fetch_scene_values_construct_and_step(env_id, size, offset, height, radius):
    scene_kwargs = dict(gripper_init_size=size, gripper_init_offset=offset, gripper_init_height=height,
                        object_radius=radius)  # fmt: skip
    make_and_step(env_id, scene_kwargs=scene_kwargs)


@ONE_GOOD
@given(n_objects=st.integers(1, 5), size=st.floats(0.0, 0.3), radius=st.floats(0.1, 0.3))  # 5 discs fit at 0.1 m
def test_good_point_values_construct_and_step(n_objects, size, radius):
    env = make_and_step("BimanualPointRearrange-v0", n_objects=n_objects,
                        scene_kwargs=dict(gripper_init_size=size, object_radius=radius))  # fmt: skip
    assert env.layout.n_regions == n_objects


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("BimanualRearrange-v0", {"n_objects": 14}),  # the most that fit the default object circle
        ("BimanualStackTower-v0", {"n_objects": 4, "n_towers": 2, "goal_height_range": (0.1, 0.1)}),
        ("BimanualAdjustBar-v0", {"mass": 0.5, "length": 1.0}),
        ("BimanualOpenBoxPlace-v0", {"stiffness": 1e-3, "damping": 1e3}),
    ],
)
def test_boundary_values_construct_and_step(env_id, kwargs):
    make_and_step(env_id, **kwargs)


def test_start_square_filled_by_an_obstacle_names_the_parameters():
    env = env_class("BimanualPushDoor-v0")(scene_kwargs=dict(gripper_init_size=0.0, gripper_init_offset=0.06))
    with pytest.raises(ValueError, match=r"gripper_init_offset=0\.06, gripper_init_size=0\.0"):
        env.reset(seed=0)


# -- actions ---------------------------------------------------------------------------------------------------------

_ENVS: dict[str, gym.Env] = {}


def reset_env(env_id: str) -> gym.Env:
    """One raw env per task for all examples (building a Fetch scene costs more than the whole action battery)."""
    if env_id not in _ENVS:
        _ENVS[env_id] = gym.make(env_id).unwrapped
    env = _ENVS[env_id]
    env.reset(seed=0)
    return env


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_any_finite_action_steps_and_others_are_refused(env_id, data):
    env = reset_env(env_id)
    shape = env.action_space.shape
    action = data.draw(st.lists(st.floats(-1e6, 1e6), min_size=shape[0], max_size=shape[0]).map(np.array))
    observation, reward, *_ = env.step(action)  # out-of-range values are clipped, as in gymnasium-robotics' Fetch
    assert all(np.all(np.isfinite(v)) for v in observation.values()) and np.isfinite(reward)
    bad = action.copy()
    bad[data.draw(st.integers(0, shape[0] - 1))] = data.draw(NON_FINITE)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(bad)
    wrong_length = data.draw(st.integers(0, 2 * shape[0]).filter(lambda n: n != shape[0]))
    with pytest.raises(ValueError, match="action must have shape"):
        env.step(np.zeros(wrong_length))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_before_reset_is_refused(env_id):
    env = gym.make(env_id).unwrapped
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.step(env.action_space.sample())
