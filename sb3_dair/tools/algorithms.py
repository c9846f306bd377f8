"""The one algorithm registry of the command-line programs: ``--algo`` names, their classes, how a saved model's
algorithm is recognised, and which names the zoo launcher adds to rl_zoo3 and which config files they have."""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from stable_baselines3.common.base_class import BaseAlgorithm


@dataclass(frozen=True)
class Algorithm:
    """One ``--algo`` name.

    :param name: the name (rl_zoo3's, for those it knows)
    :param target: ``module:Class`` of the algorithm, imported on demand
    :param policy_modules: module prefixes of a saved ``policy_class`` that identify this algorithm (``()``: never
        detected, e.g. ``attention`` is saved as ``dair``)
    :param config_stem: its config files ``zoo_configs/<stem>.yml`` / ``<stem>_cpu.yml`` (``None``: none)
    :param added_to_zoo: :func:`sb3_dair.zoo.register_algos` adds it to rl_zoo3 (the others are rl_zoo3's own)
    :param transfers_object_counts: its models run on another number of objects than they were trained on (the
        attention networks; a fixed-input MLP cannot)
    """

    name: str
    target: str
    policy_modules: tuple[str, ...] = ()
    config_stem: str | None = None
    added_to_zoo: bool = False
    transfers_object_counts: bool = False

    def load_class(self) -> type[BaseAlgorithm]:
        module, name = self.target.split(":")
        return getattr(importlib.import_module(module), name)


#: every algorithm, by ``--algo`` name (DDPG and A2C models are detected as TD3 and PPO: they save the same policies)
ALGORITHMS: dict[str, Algorithm] = {
    algorithm.name: algorithm
    for algorithm in (
        Algorithm(
            "dair", "sb3_dair.dair.sac:SAC", ("sb3_dair.dair",), "dair", added_to_zoo=True, transfers_object_counts=True
        ),
        # the paper's Attention baseline: the DAIR class with dair_coef 0 (its configs set it)
        Algorithm(
            "attention", "sb3_dair.dair.sac:SAC", (), "attention", added_to_zoo=True, transfers_object_counts=True
        ),
        # per-agent SAC+MLP (sb3_dair.mlp.PerAgentMlpPolicy): sb3_dair.SAC with a fixed-input policy
        Algorithm("per_agent_sac", "sb3_dair.dair.sac:SAC", ("sb3_dair.mlp",)),
        Algorithm("maddpg", "sb3_dair.maddpg:MADDPG", ("sb3_dair.maddpg",), "maddpg", added_to_zoo=True),
        Algorithm("sac", "stable_baselines3:SAC", ("stable_baselines3.sac",), "sac_mlp"),
        Algorithm("td3", "stable_baselines3:TD3", ("stable_baselines3.td3",)),
        Algorithm("ddpg", "stable_baselines3:DDPG"),
        Algorithm("ppo", "stable_baselines3:PPO", ("stable_baselines3.common.policies",)),
        Algorithm("a2c", "stable_baselines3:A2C"),
        Algorithm("tqc", "sb3_contrib:TQC", ("sb3_contrib.tqc",)),
    )
}

#: config file stem (``zoo_configs/<stem>.yml``, without ``_cpu``) -> algorithm name
CONFIG_ALGOS: dict[str, str] = {a.config_stem: a.name for a in ALGORITHMS.values() if a.config_stem is not None}


def algorithm_class(name: str) -> type[BaseAlgorithm]:
    """The class of an ``--algo`` name; ``ValueError`` naming the choices otherwise."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {sorted(ALGORITHMS)}")
    return ALGORITHMS[name].load_class()


def detect_algorithm(policy_module: str) -> str | None:
    """The algorithm whose policies live in ``policy_module`` (a saved ``policy_class.__module__``), or ``None``."""
    return next(
        (a.name for a in ALGORITHMS.values() if any(policy_module.startswith(p) for p in a.policy_modules)), None
    )


def zoo_algorithms() -> dict[str, type[BaseAlgorithm]]:
    """The algorithms :func:`sb3_dair.zoo.register_algos` adds to rl_zoo3's ``ALGOS``, by name."""
    return {a.name: a.load_class() for a in ALGORITHMS.values() if a.added_to_zoo}
