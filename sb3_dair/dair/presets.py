"""Hyper-parameter presets for :class:`sb3_dair.SAC`.

``paper_preset()`` is the paper's setting (Adam lr 1e-4, gamma 0.98, buffer 1e6, batch 512, 512-d encoders, HER
future k=4): GPU work at paper scale. ``cpu_preset()`` is a small, fast setting meant for ``BimanualPointRearrange-v0``
with one disc on 2 CPU cores; it is *not yet tuned*: measured, 150k env steps (37k updates, ~20 min on a shared 2-core
machine) reached only 0.06 deterministic success (see ``docs/dair.md``). Both return plain keyword dicts for
``SAC(DairPolicy, env, **preset)``; any key can be overridden through the keyword arguments.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3 import HerReplayBuffer

HER_KWARGS = dict(n_sampled_goal=4, goal_selection_strategy="future")


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in overrides.items():
        if key in ("policy_kwargs", "replay_buffer_kwargs") and isinstance(value, dict):
            merged[key] = {**merged.get(key, {}), **value}
        else:
            merged[key] = value
    return merged


def paper_preset(**overrides: Any) -> dict[str, Any]:
    """The paper's hyper-parameters (section 5 and appendix), with HER ``future`` k=4.

    :param overrides: keyword arguments replacing (``policy_kwargs``/``replay_buffer_kwargs``: updating) the preset
    :return: keyword arguments for :class:`sb3_dair.SAC`
    """
    base = dict(
        learning_rate=1e-4,
        buffer_size=1_000_000,
        batch_size=512,
        gamma=0.98,
        dair_coef=0.05,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(HER_KWARGS),
        policy_kwargs=dict(embed_dim=512),
    )
    return _merge(base, overrides)


def cpu_preset(**overrides: Any) -> dict[str, Any]:
    """Small, fast setting for CPUs: 64-d encoders, batch 256, lr 1e-3, tau 0.05, fused Adam.

    Meant for ``BimanualPointRearrange-v0`` with few discs and 4 parallel envs (one gradient step per vectorised env
    step, i.e. per 4 transitions). Differences from the paper are deliberate, for speed: a 10x higher learning rate,
    8x narrower encoders, half the batch, the HER-paper target smoothing ``tau=0.05`` and a 2e5 buffer.

    :param overrides: keyword arguments replacing (``policy_kwargs``/``replay_buffer_kwargs``: updating) the preset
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
        gradient_steps=1,
        dair_coef=0.05,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(HER_KWARGS),
        policy_kwargs=dict(embed_dim=64, optimizer_kwargs=dict(fused=True)),
    )
    return _merge(base, overrides)
