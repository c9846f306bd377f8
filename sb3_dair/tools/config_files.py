"""Zoo config files read without rl_zoo3: the YAML mapping of env IDs and one entry with its code-like strings parsed.

Below both the zoo launcher (:mod:`sb3_dair.zoo.config` checks the entries) and the programs that read the files
themselves (the curriculum, the generalisation table), so neither has to import the other.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from sb3_dair.tools.args import parse_value

#: keys rl_zoo3 evaluates as Python when they are strings; :class:`~sb3_dair.zoo.experiment.ZooExperimentManager`
#: parses them with :func:`sb3_dair.tools.args.parse_value` first, so rl_zoo3 never ``eval``s them
EVALUATED_KEYS = ("policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs", "monitor_kwargs", "normalize")


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping a YAML file holds (``yaml.safe_load``); ``ValueError`` naming the file when it is not one."""
    with open(path) as file:
        content = yaml.safe_load(file)
    if not isinstance(content, dict):
        raise ValueError(f"{path}: expected a mapping of env IDs, got {type(content).__name__}")
    return content


def evaluate_value(value: Any, where: str = "config value") -> Any:
    """The value a string of :data:`EVALUATED_KEYS` stands for (:func:`sb3_dair.tools.args.parse_value`: literals
    and allowed names, never ``eval``); other values are returned unchanged."""
    return parse_value(value, where=where) if isinstance(value, str) else value


def load_entry(path: str | Path, env_id: str) -> dict[str, Any]:
    """The hyper-parameters of ``env_id`` in a zoo config, :data:`EVALUATED_KEYS` parsed (:func:`evaluate_value`)."""
    content = read_yaml(path)
    if env_id not in content:
        raise ValueError(f"{path}: no entry for {env_id} (has: {sorted(content)})")
    entry = dict(content[env_id])
    for key in EVALUATED_KEYS:
        if key in entry:
            entry[key] = evaluate_value(entry[key], f"{path}: {env_id}.{key}")
    return entry
