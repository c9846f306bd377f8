"""Loading saved models without running code from the file, and the facts a model zip keeps about its training run.

**Pickles.** An SB3 zip stores some values (spaces, schedules, the policy class, buffers) as cloudpickles: loading
such a file with ``Model.load`` runs whatever the pickle says. :func:`load_zip` instead hands SB3 a replacement for
every pickled entry (``custom_objects``), so that no pickle in the file is ever read:

- the observation / action spaces are rebuilt from the zip's readable description (to check that the model fits the
  env) and replaced by the env's own;
- the policy and buffer classes are looked up by module and name among the algorithm's policies and
  :data:`sb3_dair.tools.args.ALLOWED_NAMES`;
- schedules become constants read from their saved description (``ConstantSchedule(val=...)``; a function-valued
  schedule becomes the constant ``learning_rate`` of the file, or 0: training continued from such a file takes the
  schedule of its config, as the zoo and the curriculum do);
- the state of an interrupted rollout (last observation, episode buffers) is dropped (SB3 starts a new episode);
- the action noise is rebuilt from its saved mean and standard deviation;
- anything else pickled is refused with a message naming ``--trust-model``.

The weights are read by SB3 with ``torch.load(weights_only=True)``. ``trust_model=True`` (``--trust-model``) is the
explicit opt-in to SB3's own loading, pickles included, for files one trusts.

**The task.** Models saved by :class:`sb3_dair.SAC` and :class:`sb3_dair.MADDPG` (and every model trained through the
zoo launcher or the curriculum) record the env they were trained on in their data (``trained_task``: env ID, env and
task class, whether the env was wrapped in ``VecNormalize``); :func:`check_task` refuses to run such a model on another
task unless ``allow_other_task=True`` (``--allow-other-task``).

**VecNormalize.** :func:`find_vecnormalize` finds the statistics of the model's run where SB3's checkpoints and
rl_zoo3 put them; :func:`load_vecnormalize` reads them through a restricted unpickler that only builds the classes
such a file holds (``VecNormalize``, ``RunningMeanStd``, spaces, numpy arrays), so they need no trust either; and so
does :func:`load_replay_buffer` for replay buffers (SB3's buffer classes, arrays, ``torch.device``).
"""

from __future__ import annotations

import io
import json
import os
import pickle
import re
import warnings
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from sb3_dair.tools.args import ALLOWED_NAMES, UnsafeValueError, import_target, parse_value

#: how to opt in, quoted by every refusal
TRUST_HINT = (
    "pass --trust-model (trust_model=True) to load it with SB3's pickles, only for a file you trust: "
    "unpickling can run any code"
)
#: the data key of the training task (see :func:`task_record`)
TASK_KEY = "trained_task"
#: pickled entries that only hold the state of an interrupted rollout: SB3 starts afresh when they are ``None``
_ROLLOUT_STATE = ("_last_obs", "_last_original_obs", "_last_episode_starts", "ep_info_buffer", "ep_success_buffer")
_SCHEDULES = ("lr_schedule", "learning_rate", "clip_range", "clip_range_vf", "exploration_schedule")


class UntrustedModelError(ValueError):
    """A model file that cannot be loaded without running its pickles."""


def resolve_model_path(path: str | os.PathLike) -> Path:
    """The existing zip of ``path`` (``.zip`` may be omitted, as in ``model.save``); ``FileNotFoundError`` otherwise."""
    path = Path(path)
    for candidate in (path, path.with_name(path.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"model file not found: {path} (give the .zip written by model.save)")


def read_raw_data(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON ``data`` of a model zip as stored (pickled entries left as text, nothing unpickled).

    :raises ValueError: the file is not an SB3 model zip (corrupt, truncated, or another kind of file)
    """
    try:
        with zipfile.ZipFile(path) as archive:
            raw = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError) as error:
        raise ValueError(
            f"{path} is not a valid Stable-Baselines3 model zip (corrupt or not a model): {error}"
        ) from error
    if not isinstance(raw, dict):
        raise ValueError(f"{path} is not a valid Stable-Baselines3 model zip: its data is not a mapping")
    return raw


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


def _noise(entry: Mapping[str, Any]) -> NormalActionNoise | None:
    if not str(entry.get(":type:", "")).endswith("NormalActionNoise'>"):
        raise UntrustedModelError(f"cannot rebuild the saved action noise {entry.get(':type:')}; {TRUST_HINT}")
    mean = np.array(str(entry["_mu"]).strip("[]").split(), dtype=np.float64)
    sigma = np.array(str(entry["_sigma"]).strip("[]").split(), dtype=np.float64)
    return NormalActionNoise(mean, sigma)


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


def load_zip(
    algo_class: type[BaseAlgorithm],
    path: str | os.PathLike,
    env: gym.Env | VecEnv,
    trust_model: bool = False,
    device: str = "auto",
    **kwargs: Any,
) -> BaseAlgorithm:
    """``algo_class.load(path, env)`` without reading any pickle of the file (unless ``trust_model``).

    The caller checks that the model fits ``env`` (:func:`saved_spaces`): the env's spaces replace the saved ones.

    :param kwargs: other arguments of SB3's ``load`` (hyper-parameters overriding the saved ones, ``custom_objects``)
    """
    path = resolve_model_path(path)
    custom_objects = dict(kwargs.pop("custom_objects", None) or {})
    if not trust_model:
        custom_objects = {**safe_custom_objects(read_raw_data(path), algo_class, env), **custom_objects}
    return algo_class.load(path, env=env, device=device, custom_objects=custom_objects, **kwargs)


# --- the task a model was trained on -----------------------------------------------------------------------------


def _first_env(env: gym.Env | VecEnv) -> gym.Env | None:
    while isinstance(env, VecEnv):
        if hasattr(env, "envs"):  # DummyVecEnv: the env itself, in this process
            env = env.envs[0]
        elif hasattr(env, "venv"):
            env = env.venv
        else:
            return None  # a subprocess env: the record keeps the env ID only
    return env


def _is_normalized(env: Any) -> bool:
    while env is not None:
        if isinstance(env, VecNormalize):
            return True
        env = getattr(env, "venv", None)
    return False


def task_record(env: gym.Env | VecEnv, train_freq: Any = None) -> dict[str, Any] | None:
    """The JSON record of the task ``env`` runs: env ID, env and task classes, VecNormalize (``None`` if unknown)."""
    if isinstance(env, VecEnv):
        specs = env.get_attr("spec")
        spec = specs[0] if specs else None
    else:
        spec = env.spec
    first = _first_env(env)
    unwrapped = first.unwrapped if first is not None else None
    task = getattr(unwrapped, "task", None)
    if spec is None and unwrapped is None:
        return None
    record = {
        "env_id": None if spec is None else spec.id,
        "env_class": None if unwrapped is None else f"{type(unwrapped).__module__}.{type(unwrapped).__qualname__}",
        "task_class": None if task is None else f"{type(task).__module__}.{type(task).__qualname__}",
        "vec_normalize": _is_normalized(env),
    }
    if isinstance(train_freq, TrainFreq):
        record["train_freq"] = [int(train_freq.frequency), train_freq.unit.value]
    return record


def remember_task(model: BaseAlgorithm) -> None:
    """Record the task of ``model.env`` in the model (saved with it, see :data:`TASK_KEY`); keeps the old record
    when the model has no env."""
    if model.env is not None and (record := task_record(model.env, getattr(model, "train_freq", None))):
        setattr(model, TASK_KEY, record)


def check_task(raw: Mapping[str, Any], env: gym.Env | VecEnv, path: Any, allow_other_task: bool = False) -> None:
    """Refuse a model trained on another task than ``env``'s (the number of objects may differ).

    :param raw: the model's raw data (:func:`read_raw_data`)
    :param allow_other_task: run it anyway (``--allow-other-task``)
    :raises ValueError: the model's recorded env ID or task class differs from the env's
    """
    saved, current = raw.get(TASK_KEY), task_record(env)
    if not isinstance(saved, dict):
        warnings.warn(
            f"{path} does not record the task it was trained on (saved by an older version or by another library): "
            "cannot check that it belongs to this env",
            stacklevel=3,
        )
        return
    if current is None:
        return
    differences = [
        f"{key} {saved.get(key)!r} (env: {current[key]!r})"
        for key in ("env_id", "task_class")
        if saved.get(key) is not None and current[key] is not None and saved.get(key) != current[key]
    ]
    if differences and not allow_other_task:
        raise ValueError(
            f"{path} was trained on another task: {'; '.join(differences)}. Its observations have the same layout "
            "but mean something else; pass --allow-other-task (allow_other_task=True) to run it there anyway"
        )


# --- VecNormalize statistics -------------------------------------------------------------------------------------

_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps$")


def vecnormalize_candidates(model_path: str | os.PathLike, env_id: str | None = None) -> list[Path]:
    """Where the ``VecNormalize`` statistics of a model are written, in the order they are looked for:
    ``<stem>_vecnormalize_<N>_steps.pkl`` beside an SB3 checkpoint ``<stem>_<N>_steps.zip``, rl_zoo3's
    ``<run>/<ENV>/vecnormalize.pkl`` (also for ``best_model.zip`` and checkpoints in the run folder) and
    ``vecnormalize.pkl`` beside the model."""
    path = Path(model_path)
    folder, stem = path.parent, path.name.removesuffix(".zip")
    candidates = []
    if match := _CHECKPOINT.match(stem):
        candidates.append(folder / f"{match['prefix']}_vecnormalize_{match['steps']}_steps.pkl")
    candidates.append(folder / stem / "vecnormalize.pkl")
    if env_id is not None:
        candidates.append(folder / env_id / "vecnormalize.pkl")
    candidates.append(folder / "vecnormalize.pkl")
    return list(dict.fromkeys(candidates))


def _zoo_normalize(model_path: Path, env_id: str | None) -> bool:
    # rl_zoo3 writes <run>/<ENV>/config.yml with the run's hyper-parameters (normalize among them)
    config = model_path.parent / (env_id or model_path.name.removesuffix(".zip")) / "config.yml"
    if not config.is_file():
        return False
    return bool(read_zoo_config(config).get("normalize", False))


def find_vecnormalize(
    model_path: str | os.PathLike, raw: Mapping[str, Any] | None = None, env_id: str | None = None
) -> Path | None:
    """The ``VecNormalize`` statistics of a model's run, or ``None`` when it was trained without.

    :param raw: the model's raw data: its task record says whether it was trained on normalised observations (a model
        recorded as trained on raw ones gets ``None`` whatever files lie beside it)
    :raises FileNotFoundError: the run normalised its observations but no statistics file is where they are written
    """
    record = (raw or {}).get(TASK_KEY)
    if isinstance(record, dict) and record.get("vec_normalize") is False:
        return None  # trained on raw observations: a statistics file beside it belongs to another model
    candidates = vecnormalize_candidates(model_path, env_id)
    found = next((path for path in candidates if path.is_file()), None)
    normalized = (isinstance(record, dict) and record.get("vec_normalize")) or _zoo_normalize(Path(model_path), env_id)
    if found is None and normalized:
        raise FileNotFoundError(
            f"{model_path} was trained on VecNormalize-d observations but its statistics are missing (looked for "
            f"{', '.join(str(path) for path in candidates)}); copy the run's vecnormalize.pkl beside the model"
        )
    return found


#: the only globals a VecNormalize pickle may name (``pickle`` builds nothing else)
_VECNORMALIZE_GLOBALS = {
    ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
    ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
    ("gymnasium.spaces.dict", "Dict"),
    ("gymnasium.spaces.box", "Box"),
    ("collections", "OrderedDict"),
    ("numpy", "dtype"),
    ("numpy", "ndarray"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy.random._pickle", "__generator_ctor"),
    ("numpy.random._pickle", "__bit_generator_ctor"),
    ("numpy.random._pcg64", "PCG64"),
    ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
    ("numpy.random.bit_generator", "SeedSequence"),
}


#: ... and a replay buffer pickle (``save_replay_buffer``) these as well
_REPLAY_BUFFER_GLOBALS = _VECNORMALIZE_GLOBALS | {
    ("stable_baselines3.common.buffers", "ReplayBuffer"),
    ("stable_baselines3.common.buffers", "DictReplayBuffer"),
    ("stable_baselines3.her.her_replay_buffer", "HerReplayBuffer"),
    ("stable_baselines3.her.goal_selection_strategy", "GoalSelectionStrategy"),
    ("torch", "device"),
    ("numpy._core.numeric", "_frombuffer"),
    ("numpy.core.numeric", "_frombuffer"),
}


class _RestrictedUnpickler(pickle.Unpickler):
    """An unpickler that builds only the listed globals (the ``pickle`` documentation's "restricting globals")."""

    def __init__(self, file: Any, allowed: set[tuple[str, str]], kind: str):
        super().__init__(file)
        self.allowed, self.kind = allowed, kind

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in self.allowed:
            raise UntrustedModelError(f"a {self.kind} file does not hold {module}.{name}; refused to build it")
        return super().find_class(module, name)


def _restricted_load(path: str | os.PathLike, allowed: set[tuple[str, str]], kind: str) -> Any:
    try:
        return _RestrictedUnpickler(io.BytesIO(Path(path).read_bytes()), allowed, kind).load()
    except (pickle.UnpicklingError, EOFError, AttributeError, TypeError, IndexError) as error:
        raise ValueError(f"{path} is not a readable {kind} file: {error}") from error


def load_replay_buffer(model: BaseAlgorithm, path: str | os.PathLike, truncate_last_traj: bool = True) -> None:
    """``model.load_replay_buffer(path)`` through a restricted unpickler (only replay buffers, spaces and arrays are
    built), so that a replay buffer file runs no code either."""
    from stable_baselines3.common.buffers import ReplayBuffer
    from stable_baselines3.her.her_replay_buffer import HerReplayBuffer

    buffer = _restricted_load(path, _REPLAY_BUFFER_GLOBALS, "replay buffer")
    if not isinstance(buffer, ReplayBuffer):
        raise ValueError(f"{path} holds a {type(buffer).__name__}, not a replay buffer")
    if isinstance(buffer, HerReplayBuffer):
        buffer.set_env(model.get_env())  # type: ignore[arg-type]
        if truncate_last_traj:
            buffer.truncate_last_trajectory()
    buffer.device = model.device
    model.replay_buffer = buffer  # type: ignore[attr-defined]


def load_vecnormalize(path: str | os.PathLike, venv: VecEnv | None = None) -> VecNormalize:
    """Read ``VecNormalize`` statistics (``VecNormalize.save``) without running code: only the classes such a file
    holds are built. The result is in test mode (``training=False``, ``norm_reward=False``).

    :param venv: the VecEnv to wrap (``None``: statistics only, for :meth:`VecNormalize.normalize_obs`)
    :raises UntrustedModelError: the file names anything else
    """
    statistics = _restricted_load(path, _VECNORMALIZE_GLOBALS, "VecNormalize")
    if not isinstance(statistics, VecNormalize):
        raise ValueError(f"{path} holds a {type(statistics).__name__}, not VecNormalize statistics")
    if venv is not None:
        statistics.set_venv(venv)
    statistics.training, statistics.norm_reward = False, False
    return statistics


class _ZooConfigLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that reads the ``OrderedDict`` rl_zoo3 dumps into ``config.yml`` as a dict."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return {key: value for key, value in pairs}


_ZooConfigLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)
_ZooConfigLoader.add_constructor(
    "tag:yaml.org,2002:python/tuple", lambda loader, node: tuple(loader.construct_sequence(node, deep=True))
)


def read_zoo_config(path: str | os.PathLike) -> dict[str, Any]:
    """rl_zoo3's ``config.yml`` of a run, read without its unsafe YAML loader (only plain values and the
    ``OrderedDict`` and tuples it writes; any other Python tag is a ``yaml.YAMLError``)."""
    with open(path) as file:
        content = yaml.load(file, Loader=_ZooConfigLoader)
    return dict(content or {})


class RemembersTask:
    """Mixin of an SB3 algorithm class whose ``save`` records the task of the model's env (:func:`remember_task`),
    so that loaders can refuse to run the model on another task (:func:`check_task`)."""

    def save(self, path: Any, exclude: Any = None, include: Any = None) -> None:
        remember_task(self)  # type: ignore[arg-type]
        super().save(path, exclude, include)  # type: ignore[misc]
