"""Bad-input battery over the algorithms' numeric arguments: each bad value raises a ``TypeError`` or ``ValueError``
naming the parameter before anything is built; good values construct and train."""

import math

import gymnasium as gym
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from sb3_dair import CPU_ENV_ID, SAC, cpu_env_kwargs
from sb3_dair.maddpg import MADDPG
from sb3_dair.validation import non_negative_int, positive_float, positive_int

FEW = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
TRAINS = settings(max_examples=3, deadline=None, phases=[Phase.explicit, Phase.generate],
                  suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
NOT_NUMBERS = st.one_of(st.text(max_size=3), st.booleans(), st.none(), st.just([1]), st.just("0.1"))
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
SMALL = dict(buffer_size=500, learning_starts=20, batch_size=8, policy_kwargs=dict(embed_dim=8))
MADDPG_SMALL = dict(buffer_size=500, learning_starts=20, batch_size=8, policy_kwargs=dict(net_arch=[8]))

_ENV = {}


def env():
    """One env for every example (SB3 wraps it anew for each model)."""
    if "env" not in _ENV:
        _ENV["env"] = gym.make(CPU_ENV_ID, **cpu_env_kwargs())
    return _ENV["env"]


def below(low, strict=False):
    """Numbers below ``low`` (``low`` itself too unless ``strict``), non-finite numbers and non-numbers."""
    return st.one_of(st.floats(max_value=low, exclude_max=strict, allow_nan=False), NON_FINITE, NOT_NUMBERS)


def not_count(minimum):
    return st.one_of(st.integers(max_value=minimum - 1), st.floats(allow_nan=True), NOT_NUMBERS)


SAC_BAD = {
    "dair_coef": below(0.0, strict=True),
    "ent_coef": st.one_of(below(0.0), st.sampled_from(["auto_0", "auto_-1", "auto_nan", "auto_x", "fixed", "auto_"])),
    "target_entropy": st.one_of(NON_FINITE, st.sampled_from(["-2", "none", [1.0]])),
    "learning_rate": st.one_of(below(0.0), st.just("1e-3")),
    "batch_size": not_count(1),
    "buffer_size": not_count(1),
    "learning_starts": not_count(0),
    "gamma": st.one_of(below(0.0, strict=True), st.floats(min_value=1.0, exclude_min=True)),
    "tau": st.one_of(below(0.0, strict=True), st.floats(min_value=1.0, exclude_min=True)),
    "gradient_steps": st.one_of(st.integers(max_value=-2), st.just(0), st.floats(allow_nan=True), NOT_NUMBERS),
}
MADDPG_BAD = {
    "n_agents": st.one_of(st.integers(max_value=0), st.floats(allow_nan=True), st.text(max_size=2), st.booleans()),
    "exploration_noise_std": below(0.0, strict=True),
    "target_policy_noise": below(0.0, strict=True),
    "target_noise_clip": below(0.0, strict=True),
    "policy_delay": not_count(1),
    "batch_size": not_count(1),
    "learning_rate": below(0.0),
}


def check_named_error(name, build):
    with pytest.raises((TypeError, ValueError)) as raised:
        build()
    assert name in str(raised.value), (name, raised.value)


@pytest.mark.parametrize("name", list(SAC_BAD))
def test_bad_sac_arguments_name_the_parameter(name):
    @FEW
    @given(value=SAC_BAD[name])
    def check(value):
        check_named_error(name, lambda: SAC("DairPolicy", env(), **{**SMALL, name: value}))

    check()


@pytest.mark.parametrize("name", ["embed_dim", "attention_dim", "head_dim"])
@FEW
@given(value=st.one_of(st.integers(max_value=0), st.floats(allow_nan=True), st.text(max_size=2)))
def test_bad_network_widths_name_the_parameter(name, value):
    policy_kwargs = {"embed_dim": 8, name: value}
    check_named_error(name, lambda: SAC("DairPolicy", env(), **{**SMALL, "policy_kwargs": policy_kwargs}))


@pytest.mark.parametrize("name", list(MADDPG_BAD))
def test_bad_maddpg_arguments_name_the_parameter(name):
    @FEW
    @given(value=MADDPG_BAD[name])
    def check(value):
        check_named_error(name, lambda: MADDPG("MultiInputPolicy", env(), **{**MADDPG_SMALL, name: value}))

    check()


@pytest.mark.parametrize("n_agents", [1, 3, 4])
def test_maddpg_agent_count_must_match_the_robots(n_agents):
    with pytest.raises(ValueError, match=r"n_agents must equal the env's number of robots \(2"):
        MADDPG("MultiInputPolicy", env(), n_agents=n_agents, **MADDPG_SMALL)


@TRAINS
@given(
    dair_coef=st.floats(0.0, 1.0),
    ent_coef=st.one_of(st.just("auto"), st.floats(0.01, 1.0), st.floats(0.01, 2.0).map(lambda v: f"auto_{v}")),
    gamma=st.floats(0.0, 1.0),
    batch_size=st.integers(1, 32),
)
def test_good_sac_arguments_construct_and_train(dair_coef, ent_coef, gamma, batch_size):
    kwargs = {**SMALL, "batch_size": batch_size}
    model = SAC("DairPolicy", env(), dair_coef=dair_coef, ent_coef=ent_coef, gamma=gamma, **kwargs).learn(30)
    assert model._n_updates > 0 and model.dair_coef == dair_coef


@TRAINS
@given(noise=st.floats(0.0, 1.0), target_noise=st.floats(0.0, 0.5), delay=st.integers(1, 3))
def test_good_maddpg_arguments_construct_and_train(noise, target_noise, delay):
    model = MADDPG("MultiInputPolicy", env(), n_agents=2, exploration_noise_std=noise, target_policy_noise=target_noise,
                   policy_delay=delay, **MADDPG_SMALL).learn(30)  # fmt: skip
    assert model._n_updates > 0 and model.n_agents == 2


def test_loading_a_zip_of_another_algorithm_names_it(tmp_path):
    SAC("DairPolicy", env(), **SMALL).save(tmp_path / "dair.zip")
    MADDPG("MultiInputPolicy", env(), **MADDPG_SMALL).save(tmp_path / "maddpg.zip")
    with pytest.raises(TypeError, match=r"saved with sb3_dair\.SAC\? Load such a zip with sb3_dair\.SAC\.load"):
        MADDPG.load(tmp_path / "dair.zip")
    with pytest.raises(TypeError, match=r"saved with sb3_dair\.MADDPG\?"):
        SAC.load(tmp_path / "maddpg.zip")


@pytest.mark.parametrize(
    ("parse", "good", "bad"),
    [
        (positive_int, {"1": 1, "16": 16}, ["0", "-3", "1.5", "x", ""]),
        (non_negative_int, {"0": 0, "7": 7}, ["-1", "nan", "2.0"]),
        (positive_float, {"0.5": 0.5, "3": 3.0}, ["0", "-1", "nan", "inf", "x"]),
    ],
)
def test_command_line_types(parse, good, bad):
    import argparse

    assert {text: parse(text) for text in good} == good
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError, match="must be"):
            parse(text)
