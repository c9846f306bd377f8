"""Hyper-parameter presets for :class:`sb3_dair.SAC`, and the CPU-sized task the CPU preset is measured on.

``paper_preset()`` is the paper's setting (Adam lr 1e-4, gamma 0.98, buffer 1e6, batch 512, 512-d encoders, HER
future k=4, 40 updates after every two episodes): GPU work at paper scale. ``cpu_preset()`` is a small, fast setting
for 2 CPU cores, meant for ``BimanualPointRearrange-v0`` in the configuration ``cpu_env_kwargs()`` with 4 parallel
envs (measurements in ``docs/dair.md``). The presets return plain keyword dicts for ``SAC(DairPolicy, env,
**preset)``; any key can be overridden through the keyword arguments.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3 import HerReplayBuffer

from bimanual_gym.configs import point_rearrange_kwargs

HER_KWARGS = dict(n_sampled_goal=4, goal_selection_strategy="future")
#: the paper's update schedule, "after every two episodes" (section 5), with the HER baselines' 40 gradient steps per
#: two-episode cycle for the number the paper leaves open (why: docs/zoo.md, "Gradient steps per update"); the zoo's
#: paper-scale files use the same (tests/test_zoo.py)
PAPER_TRAIN_FREQ = (2, "episode")
PAPER_GRADIENT_STEPS = 40
#: the env the CPU preset is sized for (with ``cpu_env_kwargs()`` and ``CPU_N_ENVS`` envs)
CPU_ENV_ID = "BimanualPointRearrange-v0"
CPU_N_ENVS = 4
#: the paper does not say how inputs are normalised; x10 brings table positions (metres) to O(1), see EntityExtractor
INPUT_SCALE = 10.0


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` updated with ``overrides``; dict values (``policy_kwargs``, ``scene_kwargs``, ...) are updated one
    level deep instead of replaced: dicts inside them (``optimizer_kwargs``, ``features_extractor_kwargs``) are
    replaced whole, so ``policy_kwargs=dict(features_extractor_kwargs={})`` drops the input scale and a custom
    ``features_extractor_class`` needs its own ``features_extractor_kwargs``."""
    merged = dict(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def paper_preset(**overrides: Any) -> dict[str, Any]:
    """The paper's hyper-parameters (section 5 and appendix), with HER ``future`` k=4, the update schedule of
    :data:`PAPER_TRAIN_FREQ` and :data:`PAPER_GRADIENT_STEPS` (40 gradient steps after every two episodes; SB3
    counts episodes with one env only, so with several envs give ``train_freq`` in steps) and the input scale of
    :data:`INPUT_SCALE` (choices of ours where the paper is silent).

    :param overrides: keyword arguments replacing (dict values: updating) the preset
    :return: keyword arguments for :class:`sb3_dair.SAC`
    """
    base = dict(
        learning_rate=1e-4,
        buffer_size=1_000_000,
        batch_size=512,
        gamma=0.98,
        train_freq=PAPER_TRAIN_FREQ,
        gradient_steps=PAPER_GRADIENT_STEPS,
        dair_coef=0.05,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(HER_KWARGS),
        policy_kwargs=dict(embed_dim=512, features_extractor_kwargs=dict(input_scale=INPUT_SCALE)),
    )
    return _merge(base, overrides)


def cpu_preset(**overrides: Any) -> dict[str, Any]:
    """Small, fast setting for CPUs: 64-d encoders, batch 256, lr 1e-3, tau 0.05, inputs x10, fused Adam, and
    the gradient step compiled for ``learn`` calls of 20k updates or more (``compile="auto"``;
    ``cpu_preset(compile=False)`` runs it eagerly).

    Meant for ``CPU_ENV_ID`` with ``cpu_env_kwargs()`` and ``CPU_N_ENVS`` = 4 parallel envs: two gradient steps per
    vectorised env step, i.e. one update per two transitions. Differences from the paper are deliberate, for speed:
    a 10x higher learning rate, 8x narrower encoders, half the batch, the HER-paper target smoothing ``tau=0.05`` and
    a 2e5 buffer.

    :param overrides: keyword arguments replacing (dict values: updating) the preset
    :return: keyword arguments for :class:`sb3_dair.SAC`
    """
    base = dict(
        learning_rate=1e-3,
        buffer_size=200_000,
        batch_size=256,
        gamma=0.98,
        tau=0.05,
        learning_starts=1_000,
        train_freq=1,
        gradient_steps=2,
        dair_coef=0.05,
        compile="auto",
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(HER_KWARGS),
        policy_kwargs=dict(
            embed_dim=64, optimizer_kwargs=dict(fused=True), features_extractor_kwargs=dict(input_scale=INPUT_SCALE)
        ),
    )
    return _merge(base, overrides)


def cpu_env_kwargs(**overrides: Any) -> dict[str, Any]:
    """The CPU-sized configuration of ``BimanualPointRearrange-v0`` that ``cpu_preset()`` is measured on.

    One disc; objects and goals in a 12 cm circle (paper: 20 cm); each point starts in a 10 cm square centred 12 cm
    from the table centre on its side (default: 30 cm squares 17.5 cm out), so a random point touches the disc often;
    30 steps per disc (paper: 50). Same table, physics, reward and 5 cm success threshold as the default task.

    :param overrides: keyword arguments of the env replacing (``scene_kwargs``: updating) this configuration
    :return: keyword arguments for ``gym.make(CPU_ENV_ID, **kwargs)``
    """
    base = point_rearrange_kwargs(n_objects=1)  # the geometry lives with the envs: bimanual_gym.configs
    return _merge(base, overrides)
