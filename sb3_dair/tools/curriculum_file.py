"""The curriculum file (``zoo_configs/curriculum*.yml``): env IDs mapped to their stages, checked on reading.

Read by :mod:`sb3_dair.curriculum`, which trains the stages, and by :func:`sb3_dair.zoo.check_config`, which checks
the files before a run: the schema lives below both.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from sb3_dair.tools.config_files import read_yaml


def _check_int(value: Any, name: str, minimum: int) -> int:
    # YAML reads 1.2e5 as a float: whole floats are accepted as counts, strings and bools are not
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value) or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


@dataclasses.dataclass(frozen=True)
class Stage:
    """One curriculum stage.

    :param n_objects: number of objects (interaction regions) of the stage's task
    :param n_timesteps: sample budget of the stage
    :param success_threshold: end the stage early once the training success rate over the last ``success_window``
        episodes reaches this value (``None``: always use the whole budget)
    :param success_window: number of training episodes averaged for ``success_threshold``
    :param env_kwargs: other env arguments of this stage (added to the zoo entry's ``env_kwargs``)
    """

    n_objects: int
    n_timesteps: int
    success_threshold: float | None = None
    success_window: int = 100
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_objects", _check_int(self.n_objects, "n_objects", 1))
        object.__setattr__(self, "n_timesteps", _check_int(self.n_timesteps, "n_timesteps", 1))
        object.__setattr__(self, "success_window", _check_int(self.success_window, "success_window", 1))
        threshold = self.success_threshold
        if threshold is not None and (
            isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not 0 < threshold <= 1
        ):
            raise ValueError(f"success_threshold must be a number in (0, 1] or null, got {threshold!r}")
        if not isinstance(self.env_kwargs, dict):
            raise ValueError(f"env_kwargs must be a mapping, got {self.env_kwargs!r}")
        if "n_objects" in self.env_kwargs:
            raise ValueError("env_kwargs must not set n_objects: it is the stage's own n_objects")


@dataclasses.dataclass(frozen=True)
class Curriculum:
    """The stages of one env and the number of evaluation episodes after each stage."""

    stages: tuple[Stage, ...]
    eval_episodes: int = 50

    def __post_init__(self) -> None:
        object.__setattr__(self, "eval_episodes", _check_int(self.eval_episodes, "eval_episodes", 1))
        if not self.stages:
            raise ValueError("a curriculum needs at least one stage")


def load_curriculum(path: str | Path, env_id: str) -> Curriculum:
    """Read the curriculum of ``env_id`` from a curriculum file; ``ValueError`` naming the file, the stage and the key
    on unknown keys or bad values."""
    content = read_yaml(path)
    if env_id not in content:
        raise ValueError(f"{path}: no curriculum for {env_id} (has: {sorted(content)})")
    if not isinstance(content[env_id], dict):
        raise ValueError(f"{path}: {env_id}: expected a mapping with 'stages', got {content[env_id]!r}")
    entry = dict(content[env_id])
    unknown = set(entry) - {field.name for field in dataclasses.fields(Curriculum)}
    stage_keys = {field.name for field in dataclasses.fields(Stage)}
    raw_stages = entry.pop("stages", None) or []
    if not isinstance(raw_stages, list) or not all(isinstance(stage, dict) for stage in raw_stages):
        raise ValueError(f"{path}: {env_id}: stages must be a list of mappings")
    for index, stage in enumerate(raw_stages):
        unknown |= {f"stages[{index}].{key}" for key in set(stage) - stage_keys}
    if unknown:
        raise ValueError(f"{path}: {env_id}: unknown key(s) {sorted(unknown)}")
    stages = []
    for index, stage in enumerate(raw_stages):
        try:
            stages.append(Stage(**stage))
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path}: {env_id}: stages[{index}]: {error}") from error
    if not stages:
        raise ValueError(f"{path}: {env_id}: no stages")
    try:
        return Curriculum(stages=tuple(stages), **entry)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: {env_id}: {error}") from error
