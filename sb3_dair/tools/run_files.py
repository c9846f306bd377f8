"""The files of a training run besides the model zip, read without running code: ``VecNormalize`` statistics,
replay buffers and rl_zoo3's ``config.yml``.

:func:`find_vecnormalize` finds the statistics of a model's run where SB3's checkpoints and rl_zoo3 put them;
:func:`load_vecnormalize` and :func:`load_replay_buffer` read pickles through a restricted unpickler that only builds
the classes such files hold (``VecNormalize``, ``RunningMeanStd``, SB3's buffers, spaces, numpy arrays,
``torch.device``), so they need no trust; :func:`read_zoo_config` reads rl_zoo3's ``config.yml`` without its unsafe
YAML loader.
"""

from __future__ import annotations

import io
import os
import pickle
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from sb3_dair.tools.model_files import UntrustedModelError
from sb3_dair.tools.task_record import TASK_KEY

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
