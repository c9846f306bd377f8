"""Loading saved models without running code from the file.

An SB3 zip stores some values (spaces, schedules, the policy class, buffers) as cloudpickles: loading such a file with
``Model.load`` runs whatever the pickle says. :meth:`sb3_dair.tools.model_zip.ModelFile.load` instead hands SB3 a
replacement for every pickled entry (:func:`safe_custom_objects`), so that no pickle in the file is ever read:

- the observation / action spaces are rebuilt from the zip's readable description (to check that the model fits the
  env) and replaced by the env's own;
- the policy and buffer classes are looked up by module and name among the algorithm's policies and
  :data:`sb3_dair.tools.args.ALLOWED_NAMES`;
- schedules become constants read from their saved description (``ConstantSchedule(val=...)``; a function-valued
  schedule becomes the constant ``learning_rate`` of the file, or 0: training continued from such a file takes the
  schedule of its config, as the zoo and the curriculum do);
- the state of an interrupted rollout (last observation, episode buffers) is dropped (SB3 starts a new episode);
- the action noise (normal, or SB3's per-env copies of one normal noise with several envs) is rebuilt from its saved
  mean and standard deviation;
- anything else pickled is refused with a message naming ``--trust-model``.

The weights are read by SB3 with ``torch.load(weights_only=True)``. ``trust_model=True`` (``--trust-model``) is the
explicit opt-in to SB3's own loading, pickles included, for files one trusts. The run's other files (VecNormalize
statistics, replay buffers) are read by :mod:`sb3_dair.tools.run_files`; the task a model records by
:mod:`sb3_dair.tools.task_record`; the zip itself, full or slim, once, by :mod:`sb3_dair.tools.model_zip`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise, VectorizedActionNoise
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule
from stable_baselines3.common.vec_env import VecEnv

from sb3_dair.tools.args import ALLOWED_NAMES, UnsafeValueError, import_target, parse_value
from sb3_dair.tools.task_record import TASK_KEY

#: how to opt in, quoted by every refusal
TRUST_HINT = (
    "pass --trust-model (trust_model=True) to load it with SB3's pickles, only for a file you trust: "
    "unpickling can run any code"
)
#: pickled entries that only hold the state of an interrupted rollout: SB3 starts afresh when they are ``None``
_ROLLOUT_STATE = ("_last_obs", "_last_original_obs", "_last_episode_starts", "ep_info_buffer", "ep_success_buffer")
_SCHEDULES = ("lr_schedule", "learning_rate", "clip_range", "clip_range_vf", "exploration_schedule")


class UntrustedModelError(ValueError):
    """A model file that cannot be loaded without running its pickles."""


def _pickled(value: Any) -> bool:
    return isinstance(value, dict) and ":serialized:" in value


def _array(text: Any, shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray:
    values = str(text).replace("[", " ").replace("]", " ").split()
    return np.array(values, dtype=dtype).reshape(shape)  # "..." (numpy's abbreviation) raises ValueError


def _box(low: Any, high: Any, shape: tuple[int, ...], dtype: type) -> spaces.Box:
    return spaces.Box(low, high, shape, dtype=dtype)


#: the names a saved space description may use (``Box(-inf, inf, (2,), float32)``)
_SPACE_NAMES: dict[str, Any] = {
    "Box": _box,
    "Discrete": spaces.Discrete,
    **{name: getattr(np, name) for name in ("float16", "float32", "float64", "int8", "int16", "int32", "int64")},
    **{name: getattr(np, name) for name in ("uint8", "uint16", "uint32", "uint64", "bool_")},
}


def saved_space(entry: Any, name: str = "space") -> gym.Space:
    """Rebuild a saved Box / Discrete / Dict space from the readable part of its zip entry (its pickle is not read).

    :raises UntrustedModelError: a space kind or description that cannot be rebuilt without the pickle
    """
    if not _pickled(entry):
        raise UntrustedModelError(f"{name}: not a saved space")
    kind = str(entry.get(":type:", ""))
    try:
        if kind.endswith("spaces.box.Box'>"):
            shape, dtype = tuple(entry["_shape"]), np.dtype(entry["dtype"])
            return spaces.Box(_array(entry["low"], shape, dtype), _array(entry["high"], shape, dtype), dtype=dtype)
        if kind.endswith("spaces.discrete.Discrete'>"):
            return spaces.Discrete(int(entry["n"]), start=int(entry.get("start", 0)))
        if kind.endswith("spaces.dict.Dict'>"):
            return spaces.Dict(parse_value(entry["spaces"], where=name, names=_SPACE_NAMES))
    except (KeyError, TypeError, ValueError) as error:
        raise UntrustedModelError(
            f"cannot rebuild the saved {name} ({kind}) without its pickle ({error}); {TRUST_HINT}"
        ) from error
    raise UntrustedModelError(f"cannot rebuild a saved {name} of type {kind} without its pickle; {TRUST_HINT}")


def saved_spaces(raw: Mapping[str, Any], path: Any = "model") -> tuple[gym.Space, gym.Space]:
    """The saved ``(observation_space, action_space)`` of a model's raw data (see :func:`saved_space`)."""
    if "observation_space" not in raw or "action_space" not in raw:
        raise ValueError(f"{path} has no observation/action spaces; it is not a loadable SB3 model")
    return saved_space(raw["observation_space"], "observation space"), saved_space(raw["action_space"], "action space")


_FUNCTION = re.compile(r"<function ([\w.]+)\.\w+ at ")


def _class_names(entry: Mapping[str, Any]) -> set[str]:
    # A pickled class keeps its own attributes in readable form: its methods' reprs carry the class's qualified name.
    return {match.group(1) for value in entry.values() if isinstance(value, str) for match in _FUNCTION.finditer(value)}


def saved_class(entry: Mapping[str, Any], candidates: list[type], name: str) -> type:
    """The class among ``candidates`` (and :data:`ALLOWED_NAMES`) a pickled class entry stands for."""
    module = entry.get("__module__")
    known = [*candidates, *(import_target(target) for target in ALLOWED_NAMES.values() if ":" in target)]
    same_module = list(dict.fromkeys(cls for cls in known if isinstance(cls, type) and cls.__module__ == module))
    named = [cls for cls in same_module if cls.__qualname__ in _class_names(entry)]
    named = named or [cls for cls in same_module if cls.__doc__ == entry.get("__doc__")]
    if len(named) == 1:
        return named[0]
    if len(same_module) == 1 and not _class_names(entry):
        return same_module[0]
    raise UntrustedModelError(f"the saved {name} (module {module!r}) is none of the known classes; {TRUST_HINT}")


_SCHEDULE_NAMES = {"ConstantSchedule": ConstantSchedule, "LinearSchedule": LinearSchedule}


def _schedule(key: str, entry: Mapping[str, Any], raw: Mapping[str, Any]) -> Any:
    text = entry.get("value_schedule")
    if isinstance(text, str):
        try:
            return FloatSchedule(parse_value(text, where=key, names=_SCHEDULE_NAMES))
        except (UnsafeValueError, TypeError):
            pass
    constant = raw.get("learning_rate") if key in ("lr_schedule", "learning_rate") else None
    value = float(constant) if isinstance(constant, (int, float)) else 0.0
    return FloatSchedule(value) if key != "learning_rate" else value


#: ``repr`` of a NormalActionNoise, as SB3 writes it for the base noise of a VectorizedActionNoise
_NORMAL_NOISE_REPR = re.compile(r"NormalActionNoise\(mu=\[(?P<mu>[^\]]*)\], sigma=\[(?P<sigma>[^\]]*)\]\)")


def _floats(text: str) -> np.ndarray:
    return np.array(str(text).strip("[]").split(), dtype=np.float64)


def _noise(entry: Mapping[str, Any]) -> NormalActionNoise | VectorizedActionNoise:
    kind = str(entry.get(":type:", ""))
    if kind.endswith(".NormalActionNoise'>"):
        return NormalActionNoise(_floats(entry["_mu"]), _floats(entry["_sigma"]))
    if kind.endswith(".VectorizedActionNoise'>"):
        base = _NORMAL_NOISE_REPR.fullmatch(str(entry.get("_base_noise", "")).strip())
        n_envs = entry.get("n_envs")
        if base is not None and isinstance(n_envs, int) and not isinstance(n_envs, bool) and n_envs >= 1:
            return VectorizedActionNoise(NormalActionNoise(_floats(base["mu"]), _floats(base["sigma"])), n_envs)
    raise UntrustedModelError(f"cannot rebuild the saved action noise {entry.get(':type:')}; {TRUST_HINT}")


def safe_custom_objects(raw: Mapping[str, Any], algo_class: type[BaseAlgorithm], env: gym.Env | VecEnv) -> dict:
    """SB3 ``custom_objects`` replacing every pickled entry of a model's data (see the module docstring).

    :raises UntrustedModelError: an entry that cannot be replaced without its pickle
    """
    policies = list(getattr(algo_class, "policy_aliases", {}).values())
    objects: dict[str, Any] = {}
    for key, entry in raw.items():
        if not _pickled(entry):
            continue
        if key in ("observation_space", "action_space"):
            objects[key] = getattr(env, key)
        elif key == "policy_class":
            objects[key] = saved_class(entry, policies, "policy class")
        elif key in ("replay_buffer_class", "rollout_buffer_class"):
            objects[key] = saved_class(entry, [], key.replace("_", " "))
        elif key in _SCHEDULES:
            objects[key] = _schedule(key, entry, raw)
        elif key in _ROLLOUT_STATE:
            objects[key] = None
        elif key == "train_freq":
            saved = raw.get(TASK_KEY, {}).get("train_freq") if isinstance(raw.get(TASK_KEY), dict) else None
            frequency, unit = saved or (1, "step")
            objects[key] = TrainFreq(int(frequency), TrainFrequencyUnit(unit))
        elif key == "action_noise":
            objects[key] = _noise(entry)
        elif key == "policy_kwargs":
            objects[key] = _policy_kwargs(entry)
        else:
            raise UntrustedModelError(f"the model's {key!r} is stored as a pickle and cannot be rebuilt; {TRUST_HINT}")
    return objects


def _policy_kwargs(entry: Mapping[str, Any]) -> dict[str, Any]:
    # A dict with classes in it (activation_fn=nn.ReLU) is pickled whole; its readable copy names each class.
    reprs = {
        f"<class '{cls.__module__}.{cls.__qualname__}'>": cls
        for cls in (import_target(target) for target in ALLOWED_NAMES.values())
        if isinstance(cls, type)
    }
    kwargs = {}
    for key, value in entry.items():
        if key.startswith(":"):
            continue
        if isinstance(value, str) and value.startswith("<class "):
            if value not in reprs:
                raise UntrustedModelError(f"policy_kwargs[{key!r}] = {value} is not an allowed class; {TRUST_HINT}")
            kwargs[key] = reprs[value]
        elif isinstance(value, str) and value[:1] in "{[(":
            try:
                kwargs[key] = parse_value(value, where=f"policy_kwargs[{key!r}]")
            except UnsafeValueError as error:
                raise UntrustedModelError(f"{error}; {TRUST_HINT}") from error
        else:
            kwargs[key] = value
    return kwargs
