"""Adds the DAIR algorithms, their Optuna samplers and :class:`ZooExperimentManager` where rl_zoo3 looks them up."""

from __future__ import annotations

from typing import Any

import optuna
import rl_zoo3
import rl_zoo3.exp_manager
import rl_zoo3.hyperparams_opt
import rl_zoo3.train
import rl_zoo3.utils
from rl_zoo3.hyperparams_opt import sample_her_params, sample_td3_params
from rl_zoo3.utils import StoreDict
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_dair.tools.algorithms import zoo_algorithms
from sb3_dair.tools.args import parse_pairs

#: rl_zoo3 algorithm names added by :func:`register_algos` (from :data:`sb3_dair.tools.algorithms.ALGORITHMS`; SAC+MLP
#: is rl_zoo3's own ``"sac"``). ``"attention"`` is the same class as ``"dair"``: its configs set ``dair_coef: 0.0``.
ZOO_ALGOS: dict[str, type[BaseAlgorithm]] = zoo_algorithms()

#: the modules that bound ``ALGOS`` at import time (all the same dict in rl_zoo3 2.9; updated one by one in case a
#: later version copies it). ``rl_zoo3.enjoy`` (which needs ``requests``) and ``rl_zoo3.record_video`` bind the dict
#: of ``rl_zoo3.utils`` when they are imported by the launcher, after the update.
_ALGOS_MODULES = (rl_zoo3, rl_zoo3.utils, rl_zoo3.train, rl_zoo3.exp_manager)


def convert_sac_family_params(sampled: dict[str, Any]) -> dict[str, Any]:
    """Turn the Optuna parameters of :func:`sample_dair_params` into keyword arguments of :class:`sb3_dair.SAC`.

    Also used by rl_zoo3 to load a trial (``--storage ... --study-name ... --trial-id N``).
    """
    params = dict(sampled)
    converted: dict[str, Any] = {
        "gamma": 1.0 - params.pop("one_minus_gamma"),
        "batch_size": 2 ** params.pop("batch_size_pow"),
    }
    if "train_freq" in params:
        converted["gradient_steps"] = params["train_freq"]  # one gradient step per transition and env
    her_kwargs = {key: params.pop(key) for key in ("n_sampled_goal", "goal_selection_strategy") if key in params}
    if her_kwargs:
        converted["replay_buffer_kwargs"] = her_kwargs
    return {**params, **converted}


def _sample_sac_family(trial: optuna.Trial, additional_args: dict[str, Any], tune_dair_coef: bool) -> dict[str, Any]:
    sampled: dict[str, Any] = {
        "one_minus_gamma": trial.suggest_float("one_minus_gamma", 1e-3, 0.05, log=True),
        "batch_size_pow": trial.suggest_int("batch_size_pow", 6, 10),
        "learning_rate": trial.suggest_float("learning_rate", 3e-5, 3e-3, log=True),
        "train_freq": trial.suggest_int("train_freq", 1, 8),
        "tau": trial.suggest_float("tau", 0.005, 0.1, log=True),
    }
    if tune_dair_coef:
        sampled["dair_coef"] = trial.suggest_float("dair_coef", 1e-3, 1.0, log=True)
    if additional_args["using_her_replay_buffer"]:
        her = sample_her_params(trial, {}, additional_args["her_kwargs"])["replay_buffer_kwargs"]
        sampled.update(n_sampled_goal=her["n_sampled_goal"], goal_selection_strategy=her["goal_selection_strategy"])
    converted = convert_sac_family_params(sampled)
    if "replay_buffer_kwargs" in converted:  # keep the config's other HER options (e.g. copy_info_dict)
        converted["replay_buffer_kwargs"] = {**additional_args["her_kwargs"], **converted["replay_buffer_kwargs"]}
    return converted


def sample_dair_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Optuna sampler for ``"dair"``: SAC's search space (no ``net_arch``: the config's ``policy_kwargs`` stay) plus
    ``dair_coef``; HER ``n_sampled_goal`` / strategy when the config uses ``HerReplayBuffer``."""
    return _sample_sac_family(trial, additional_args, tune_dair_coef=True)


def sample_attention_params(trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict) -> dict[str, Any]:
    """Optuna sampler for ``"attention"``: :func:`sample_dair_params` with ``dair_coef`` kept at the config's 0."""
    return _sample_sac_family(trial, additional_args, tune_dair_coef=False)


def _safe_store_dict(self: StoreDict, parser: Any, namespace: Any, values: Any, option_string: Any = None) -> None:
    setattr(namespace, self.dest, parse_pairs(values, ":", option_string or self.dest))


def register_algos() -> None:
    """Make rl_zoo3 know ``dair``, ``attention`` and ``maddpg`` (idempotent), and never ``eval`` its arguments.

    Adds them to every ``ALGOS`` dict rl_zoo3 uses (``--algo`` choices are read from it when the parser is built, so
    call this before ``rl_zoo3.train.train()`` etc.), adds their Optuna samplers and converters, and makes
    ``rl_zoo3.train`` build a :class:`~sb3_dair.zoo.experiment.ZooExperimentManager`. rl_zoo3's ``StoreDict`` (the
    parser of ``--env-kwargs``, ``-params`` / ``--hyperparams``, ``--eval-env-kwargs``), which ``eval``s each value,
    parses them with :func:`sb3_dair.tools.args.parse_pairs` instead (rl_zoo3 has no hook for this: its action
    class is patched in place, for every rl_zoo3 command of this process).
    """
    from sb3_dair.zoo.experiment import ZooExperimentManager

    StoreDict.__call__ = _safe_store_dict  # type: ignore[method-assign]

    for module in _ALGOS_MODULES:
        module.ALGOS.update(ZOO_ALGOS)
    rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER.update(
        dair=sample_dair_params, attention=sample_attention_params, maddpg=sample_td3_params
    )
    rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER.update(
        dair=convert_sac_family_params,
        attention=convert_sac_family_params,
        maddpg=rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER["td3"],
    )
    rl_zoo3.train.ExperimentManager = ZooExperimentManager  # type: ignore[misc]
