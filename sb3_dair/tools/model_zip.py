"""One model file, read once: :class:`ModelFile` holds a model zip's bytes, its data, spaces, task record and kind.

A model zip is either **full** (what SB3's ``save`` writes: the policy, the optimiser states and the learned
temperatures: everything training needs to go on) or **slim** (:mod:`sb3_dair.tools.slim_model`: the data and only
the weights that acting needs, the actor's; a DAIR model's is 0.24 MB instead of 2.77 MB). Its kind is told apart
here, from the :data:`SLIM_KEY` entry of its data. Evaluation, heatmaps, videos, attention statistics, transfer to
another object count and the generalisation table take either kind (:meth:`ModelFile.load`); whatever would train
the model further refuses a slim one (:meth:`ModelFile.require_full`, :class:`RefusesSlimTraining`).

:func:`ModelFile.open` resolves the path, reads the file and parses its ``data`` once; the checks of the loaders
(task record, spaces, ``VecNormalize`` statistics) and the loading itself all read that object. No pickle of the file
is read unless ``trust_model`` (:func:`sb3_dair.tools.model_files.safe_custom_objects` replaces every one), and its
weights are read with ``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import VecEnv

from sb3_dair.tools.algorithms import detect_algorithm
from sb3_dair.tools.model_files import safe_custom_objects, saved_spaces
from sb3_dair.tools.task_record import TASK_KEY

#: the data entry that makes a model zip slim: ``{"format": ..., "version": ..., "kept": <policy key prefix>}``
SLIM_KEY = "slim_model"
#: the member of the policy's weights in an SB3 zip
POLICY_MEMBER = "policy.pth"
#: how to get a file that trains
FULL_HINT = (
    "a slim file keeps only the policy's acting weights (no optimiser states, no critic); continue from the run's "
    "checkpoint (checkpoint/ or resume.ckpt of a study run) or from a full model.save() file instead"
)


class SlimModelError(ValueError):
    """A slim (policy-only) model file given to something that would train it further."""


def resolve_model_path(path: str | os.PathLike) -> Path:
    """The existing zip of ``path`` (``.zip`` may be omitted, as in ``model.save``); ``FileNotFoundError`` otherwise."""
    path = Path(path)
    for candidate in (path, path.with_name(path.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"model file not found: {path} (give the .zip written by model.save)")


def inference_keys(keys: Iterable[str]) -> list[str]:
    """The keys of a policy's state dict that acting needs: the actor's (``actor.*``: SAC, TD3, TQC, DAIR, MADDPG,
    whose critics and target networks only train), or all of them for a policy without a separate actor (PPO /
    A2C: one network)."""
    keys = list(keys)
    actor = [key for key in keys if key.startswith("actor.")]
    return actor or keys


@dataclass(frozen=True)
class ModelFile:
    """A model zip read once: ``path``, its bytes (``content``), ``raw`` (the JSON data as stored, nothing unpickled),
    the saved ``observation_space`` / ``action_space`` (rebuilt without their pickles) and the member names."""

    path: Path
    content: bytes
    raw: dict[str, Any]
    observation_space: gym.Space
    action_space: gym.Space
    members: tuple[str, ...]

    @classmethod
    def open(cls, path: str | os.PathLike | ModelFile) -> ModelFile:
        """Read the zip at ``path`` (``.zip`` may be omitted); a :class:`ModelFile` is returned as it is.

        :raises FileNotFoundError: no such file
        :raises ValueError: not an SB3 model zip (corrupt, truncated, another kind of file), or spaces that cannot be
            rebuilt without their pickles (:class:`~sb3_dair.tools.model_files.UntrustedModelError`)
        """
        if isinstance(path, ModelFile):
            return path
        resolved = resolve_model_path(path)
        return cls.from_bytes(resolved.read_bytes(), resolved)

    @classmethod
    def from_bytes(cls, content: bytes, path: str | os.PathLike) -> ModelFile:
        """A model zip held in memory; ``path`` names it in messages (and locates its run's other files)."""
        try:
            with zipfile.ZipFile(io.BytesIO(content)) as archive:
                members = tuple(archive.namelist())
                raw = json.loads(archive.read("data"))
        except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError) as error:
            raise ValueError(
                f"{path} is not a valid Stable-Baselines3 model zip (corrupt or not a model): {error}"
            ) from error
        if not isinstance(raw, dict):
            raise ValueError(f"{path} is not a valid Stable-Baselines3 model zip: its data is not a mapping")
        observation_space, action_space = saved_spaces(raw, path)
        return cls(Path(path), content, raw, observation_space, action_space, members)

    @classmethod
    def of_model(cls, model: BaseAlgorithm, name: str = "model in memory") -> ModelFile:
        """The full zip ``model.save`` writes, kept in memory (e.g. to transfer a model to the next stage)."""
        buffer = io.BytesIO()
        model.save(buffer)
        return cls.from_bytes(buffer.getvalue(), name)

    @property
    def slim(self) -> bool:
        """Whether this is a slim (policy-only) file."""
        return isinstance(self.raw.get(SLIM_KEY), dict)

    @property
    def kind(self) -> str:
        """``"slim"`` or ``"full"``."""
        return "slim" if self.slim else "full"

    @property
    def task(self) -> dict[str, Any] | None:
        """The task record the model was saved with (:mod:`sb3_dair.tools.task_record`), or ``None``."""
        record = self.raw.get(TASK_KEY)
        return record if isinstance(record, dict) else None

    @property
    def policy_module(self) -> str:
        """The module of the saved policy class (read from the pickle's readable part)."""
        policy = self.raw.get("policy_class")
        return str(policy.get("__module__", "")) if isinstance(policy, dict) else ""

    @property
    def algo(self) -> str | None:
        """The detected ``--algo`` name (:func:`~sb3_dair.tools.algorithms.detect_algorithm`), or ``None``."""
        return detect_algorithm(self.policy_module)

    def read_member(self, name: str) -> bytes:
        """The bytes of one member of the zip."""
        with zipfile.ZipFile(io.BytesIO(self.content)) as archive:
            return archive.read(name)

    def policy_weights(self) -> dict[str, th.Tensor]:
        """The policy's saved state dict (``torch.load(weights_only=True)``: no code runs)."""
        return th.load(io.BytesIO(self.read_member(POLICY_MEMBER)), map_location="cpu", weights_only=True)

    def require_full(self, purpose: str) -> None:
        """Refuse a slim file for ``purpose`` (something that trains the model further).

        :raises SlimModelError: naming the file, that it is slim, and how to get a full one
        """
        if self.slim:
            raise SlimModelError(f"{self.path} is a slim (policy-only) model file and cannot {purpose}; {FULL_HINT}")

    def load(
        self,
        algo_class: type[BaseAlgorithm],
        env: gym.Env | VecEnv | None = None,
        trust_model: bool = False,
        device: str = "auto",
        **kwargs: Any,
    ) -> BaseAlgorithm:
        """The model, of either kind, without reading any pickle of the file (unless ``trust_model``).

        The caller checks that the model fits ``env``: the env's spaces replace the saved ones (``env=None``: the
        saved spaces, rebuilt without their pickles, for ``predict`` alone). A slim file's model acts like the full
        one; its critic and optimisers are fresh, and :class:`RefusesSlimTraining` algorithms refuse to train it.

        :param kwargs: other arguments of SB3's ``load`` (hyper-parameters overriding the saved ones,
            ``custom_objects``)
        """
        custom_objects = dict(kwargs.pop("custom_objects", None) or {})
        if not trust_model:
            spaces_of = env if env is not None else self
            custom_objects = {**safe_custom_objects(self.raw, algo_class, spaces_of), **custom_objects}  # type: ignore[arg-type]
        elif env is None:
            custom_objects = {"observation_space": self.observation_space, "action_space": self.action_space,
                              **custom_objects}  # fmt: skip
        if not self.slim:
            return algo_class.load(io.BytesIO(self.content), env=env, device=device, custom_objects=custom_objects,
                                   **kwargs)  # fmt: skip
        return self._load_slim(algo_class, env, device, custom_objects, kwargs)

    def _load_slim(
        self,
        algo_class: type[BaseAlgorithm],
        env: gym.Env | VecEnv | None,
        device: str,
        custom_objects: dict[str, Any],
        kwargs: dict[str, Any],
    ) -> BaseAlgorithm:
        # SB3's load up to its set_parameters, which insists on the optimiser states a slim file does not have: the
        # model is built from the data, then gets the acting weights on top of its fresh ones.
        data, params, _ = load_from_zip_file(io.BytesIO(self.content), device=device, custom_objects=custom_objects)
        assert data is not None and params is not None, f"{self.path}: no data or weights"
        data.get("policy_kwargs", {}).pop("device", None)
        if env is not None:
            env = algo_class._wrap_env(env, data["verbose"])
            check_for_correct_spaces(env, data["observation_space"], data["action_space"])
            data["_last_obs"], data["n_envs"] = None, env.num_envs
        model = algo_class(policy=data["policy_class"], env=env, device=device, _init_setup_model=False)  # type: ignore[call-arg]
        model.__dict__.update(data)
        model.__dict__.update(kwargs)
        setattr(model, SLIM_KEY, {**data[SLIM_KEY], "source": str(self.path)})  # what learn() refuses, and why
        model._setup_model()
        state = model.policy.state_dict()
        wanted = set(inference_keys(state))
        saved = params.get("policy", {})
        if missing := sorted(wanted - set(saved)):
            raise ValueError(f"{self.path}: the slim file lacks the acting weights {missing[:5]} (a torn conversion?)")
        model.policy.load_state_dict({**state, **{key: saved[key] for key in wanted}})
        if model.use_sde:
            model.policy.reset_noise()  # type: ignore[operator]
        return model


def refuse_slim_training(model: BaseAlgorithm) -> None:
    """Refuse to train a model loaded from a slim file (its data carries :data:`SLIM_KEY`).

    :raises SlimModelError: naming the model's file
    """
    if isinstance(getattr(model, SLIM_KEY, None), dict):
        source = model.__dict__[SLIM_KEY].get("source", "its file")
        raise SlimModelError(
            f"this {type(model).__name__} was loaded from a slim (policy-only) model file ({source}) and cannot be "
            f"trained further; {FULL_HINT}"
        )


class RefusesSlimTraining:
    """Mixin of an SB3 algorithm class that refuses slim files where training would go on: ``Model.load`` of a slim
    file (SB3's own loader would fail on the missing optimiser states with a less helpful message) and ``learn`` of
    a model that :meth:`ModelFile.load` loaded from one."""

    @classmethod
    def load(cls, path: Any, *args: Any, **kwargs: Any) -> Any:
        if isinstance(path, (str, os.PathLike)):
            ModelFile.open(path).require_full("be loaded with Model.load() to train further (evaluate it instead)")
        return super().load(path, *args, **kwargs)  # type: ignore[misc]

    def _setup_learn(self, *args: Any, **kwargs: Any) -> Any:
        refuse_slim_training(self)  # type: ignore[arg-type]
        return super()._setup_learn(*args, **kwargs)  # type: ignore[misc]
