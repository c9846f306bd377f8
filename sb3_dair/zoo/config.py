"""Checking the zoo config files in ``zoo_configs/`` (catches typos before a long run does). The files are read by
:mod:`sb3_dair.tools.config_files`; the curriculum files' schema is :mod:`sb3_dair.tools.curriculum_file`."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator
from rl_zoo3.utils import ALGOS, get_callback_list, get_class_by_name

import bimanual_gym
from sb3_dair.tools.algorithms import ALGORITHMS, CONFIG_ALGOS
from sb3_dair.tools.config_files import EVALUATED_KEYS, evaluate_value, read_yaml
from sb3_dair.tools.config_files import load_entry as load_entry  # re-exported: it was defined here
from sb3_dair.tools.curriculum_file import load_curriculum

#: hyper-parameter keys rl_zoo3's ExperimentManager consumes itself (the others go to the algorithm's constructor)
ZOO_ONLY_KEYS = frozenset(
    {
        "n_timesteps",
        "n_envs",
        "env_kwargs",
        "monitor_kwargs",
        "callback",
        "env_wrapper",
        "vec_env_wrapper",
        "normalize",
        "frame_stack",
        "noise_type",
        "noise_std",
    }
)
#: constructor arguments the algorithm passes to its policy / replay buffer itself
_POLICY_SET_BY_ALGO = frozenset({"observation_space", "action_space", "lr_schedule"})
_BUFFER_SET_BY_ALGO = frozenset({"buffer_size", "observation_space", "action_space", "device", "n_envs", "env"})


def constructor_parameters(cls: type) -> set[str]:
    """Names of the keyword arguments ``cls(...)`` accepts, following ``**kwargs`` up the MRO."""
    names: set[str] = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        parameters = inspect.signature(klass.__init__).parameters.values()  # type: ignore[misc]
        names |= {p.name for p in parameters if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL) and p.name != "self"}
        if not any(p.kind == p.VAR_KEYWORD for p in parameters):
            break
    return names


def zoo_keys(algo: str) -> set[str]:
    """Every key a zoo config entry of ``algo`` may have."""
    return (constructor_parameters(zoo_algo_class(algo)) - {"env", "_init_setup_model"}) | ZOO_ONLY_KEYS | {"policy"}


def config_algo(path: str | Path) -> str:
    """The rl_zoo3 algorithm of an algorithm config file, from its name (``dair_cpu.yml`` -> ``"dair"``)."""
    stem = Path(path).stem.removesuffix("_cpu")
    if stem not in CONFIG_ALGOS:
        raise ValueError(f"{path}: no algorithm for config file {stem!r}; known: {sorted(CONFIG_ALGOS)}")
    return CONFIG_ALGOS[stem]


def zoo_algo_class(algo: str) -> type:
    """The class of an rl_zoo3 algorithm name: sb3_dair's registry first (no :func:`register_algos` needed, e.g. for
    ``python -m sb3_dair.zoo check``), then rl_zoo3's ``ALGOS``."""
    return ALGORITHMS[algo].load_class() if algo in ALGORITHMS else ALGOS[algo]


def _unknown(keys: Any, allowed: set[str], where: str) -> list[str]:
    return [f"{where}: unknown key {key!r}" for key in sorted(set(keys) - allowed)]


def check_entry(algo: str, env_id: str, entry: dict[str, Any]) -> list[str]:
    """Problems of one zoo config entry: unknown env, keys, policy / buffer / env / callback arguments."""
    where = f"{env_id}"
    if env_id not in bimanual_gym.ENV_IDS:
        return [f"{where}: not a registered bimanual_gym env (bimanual_gym.ENV_IDS: {bimanual_gym.ENV_IDS})"]
    problems = _unknown(entry, zoo_keys(algo), where)
    if "n_timesteps" not in entry:
        problems.append(f"{where}: n_timesteps missing")
    try:
        values = {key: evaluate_value(entry[key], f"{where}.{key}") for key in EVALUATED_KEYS if key in entry}
    except (ValueError, TypeError) as error:
        return [*problems, f"{where}: cannot read: {error}"]
    algo_class = zoo_algo_class(algo)
    policy = entry.get("policy")
    policy_class = get_class_by_name(policy) if "." in str(policy) else algo_class.policy_aliases.get(policy)
    if policy_class is None:
        problems.append(f"{where}: unknown policy {policy!r} for {algo} ({sorted(algo_class.policy_aliases)})")
    else:
        allowed = constructor_parameters(policy_class) - _POLICY_SET_BY_ALGO
        problems += _unknown(values.get("policy_kwargs", {}), allowed, f"{where}.policy_kwargs")
    if "replay_buffer_class" in values:
        allowed = constructor_parameters(values["replay_buffer_class"]) - _BUFFER_SET_BY_ALGO
        problems += _unknown(values.get("replay_buffer_kwargs", {}), allowed, f"{where}.replay_buffer_kwargs")
    env_class = load_env_creator(gym.spec(env_id).entry_point)
    problems += _unknown(entry.get("env_kwargs", {}), constructor_parameters(env_class), f"{where}.env_kwargs")
    if "is_success" not in values.get("monitor_kwargs", {}).get("info_keywords", ()):
        problems.append(f"{where}: monitor_kwargs must log info_keywords=('is_success',)")
    try:
        get_callback_list({"callback": entry.get("callback")})
    except Exception as error:
        problems.append(f"{where}.callback: {error!r}")
    return problems


def check_config(path: str | Path) -> list[str]:
    """Problems of a file in ``zoo_configs/`` (an empty list when it is fine).

    Algorithm files (``dair.yml``, ``attention_cpu.yml``, ...) are checked with :func:`check_entry`; curriculum files
    (``curriculum*.yml``) with :func:`sb3_dair.tools.curriculum_file.load_curriculum`.
    """
    try:
        content = read_yaml(path)
        if Path(path).stem.startswith("curriculum"):
            problems = [
                f"{env_id}: not a registered bimanual_gym env"
                for env_id in content
                if env_id not in bimanual_gym.ENV_IDS
            ]
            for env_id in set(content) & set(bimanual_gym.ENV_IDS):
                load_curriculum(path, env_id)
            return problems
        algo = config_algo(path)
    except (ValueError, KeyError, TypeError) as error:
        return [str(error)]
    return [problem for env_id, entry in content.items() for problem in check_entry(algo, env_id, entry)]
