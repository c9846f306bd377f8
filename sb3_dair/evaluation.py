"""Deterministic evaluation episodes of any SB3 model on a bimanual_gym env, scored with the paper's criteria.

- :func:`load_model` loads a saved model of any supported algorithm (detected from the zip), onto the env's object
  count through :func:`sb3_dair.transfer` for DAIR models, with clear errors for missing, corrupt or unfit models.
- :func:`run_episode` plays one episode and keeps its step infos, and optionally the attention of a DAIR model and the
  rendered frames (for heatmaps and videos).
- :func:`evaluate_episodes` / :func:`evaluate_bimanual` score episodes with :mod:`bimanual_gym.metrics`.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.save_util import json_to_data
from tqdm import tqdm

from bimanual_gym.metrics import DEFAULT_CONFLICT_DISTANCE, EpisodeMetrics, episode_metrics, summarize

#: ``--algo`` names: ``(module, class)`` of the algorithm, imported on demand
ALGORITHMS: dict[str, tuple[str, str]] = {
    "dair": ("sb3_dair.dair.sac", "SAC"),
    "sac": ("stable_baselines3", "SAC"),
    "maddpg": ("sb3_dair.maddpg", "MADDPG"),
    "td3": ("stable_baselines3", "TD3"),
    "ddpg": ("stable_baselines3", "DDPG"),
    "ppo": ("stable_baselines3", "PPO"),
    "a2c": ("stable_baselines3", "A2C"),
    "tqc": ("sb3_contrib", "TQC"),
}

#: module prefix of a saved ``policy_class`` -> algorithm (DDPG and A2C are read as TD3 and PPO: same policies)
_POLICY_MODULES = (
    ("sb3_dair.dair", "dair"),
    ("sb3_dair.mlp", "dair"),  # the per-agent SAC+MLP policy trains with sb3_dair.SAC
    ("sb3_dair.maddpg", "maddpg"),
    ("stable_baselines3.sac", "sac"),
    ("stable_baselines3.td3", "td3"),
    ("stable_baselines3.common.policies", "ppo"),
    ("sb3_contrib.tqc", "tqc"),
)


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    """The algorithm class of an ``--algo`` name."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    module, name = ALGORITHMS[algo]
    return getattr(__import__(module, fromlist=[name]), name)


def resolve_model_path(path: str | os.PathLike) -> Path:
    """The existing zip of ``path`` (``.zip`` may be omitted, as in ``model.save``); ``FileNotFoundError`` otherwise."""
    path = Path(path)
    for candidate in (path, path.with_name(path.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"model file not found: {path} (give the .zip written by model.save)")


def read_model_data(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON ``data`` of a saved model (no weights loaded), with ``algo`` added: the detected algorithm or ``None``.

    :raises FileNotFoundError: no such file
    :raises ValueError: the file is not an SB3 model zip (corrupt, truncated, or another kind of file)
    """
    path = resolve_model_path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            raw = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, OSError) as error:
        raise ValueError(
            f"{path} is not a valid Stable-Baselines3 model zip (corrupt or not a model): {error}"
        ) from error
    module = raw.get("policy_class", {}).get("__module__", "") if isinstance(raw.get("policy_class"), dict) else ""
    data = json_to_data(json.dumps({k: raw[k] for k in ("observation_space", "action_space") if k in raw}))
    if "observation_space" not in data or "action_space" not in data:
        raise ValueError(f"{path} has no readable observation/action spaces; it is not a loadable SB3 model")
    data["algo"] = next((algo for prefix, algo in _POLICY_MODULES if module.startswith(prefix)), None)
    data["policy_module"] = module
    return data


def _space_mismatch(name: str, model_space: gym.Space, env_space: gym.Space) -> str:
    return f"{name}: model {model_space}, env {env_space}"


def load_model(
    path: str | os.PathLike, env: gym.Env, algo: str = "auto", device: str = "cpu"
) -> tuple[BaseAlgorithm, str, bool]:
    """Load a saved model for evaluation on ``env``.

    A DAIR model saved with another number of objects is loaded through :func:`sb3_dair.transfer`; every other
    model must have been trained on exactly the env's observation and action spaces.

    :param path: the model zip
    :param env: the env it will run on
    :param algo: an :data:`ALGORITHMS` name, or ``"auto"`` to detect it from the zip's saved policy class
    :param device: torch device
    :return: ``(model, algo, transferred)``
    :raises FileNotFoundError: missing file
    :raises ValueError: corrupt file, undetectable algorithm, or a model that does not fit the env
    """
    path = resolve_model_path(path)
    data = read_model_data(path)
    if algo == "auto":
        if data["algo"] is None:
            raise ValueError(
                f"cannot detect the algorithm of {path} (policy class from {data['policy_module']!r}); "
                f"pass --algo, one of {sorted(ALGORITHMS)}"
            )
        algo = data["algo"]
    cls = algorithm_class(algo)
    if data["action_space"] != env.action_space:
        mismatch = _space_mismatch("action space", data["action_space"], env.action_space)
        raise ValueError(f"model {path} does not fit the env: {mismatch}")
    if data["observation_space"] == env.observation_space:
        try:
            return cls.load(path, env=env, device=device), algo, False
        except Exception as error:  # a zip of another algorithm, or unreadable weights
            raise ValueError(f"cannot load {path} as {cls.__name__} (--algo {algo}): {error}") from error
    if algo != "dair":
        raise ValueError(
            f"model {path} does not fit the env: "
            f"{_space_mismatch('observation space', data['observation_space'], env.observation_space)}. "
            "Only DAIR models run on another object count; check --env and --env-kwargs (e.g. n_objects)"
        )
    from sb3_dair.dair.transfer import transfer

    return transfer(str(path), env, device=device), algo, True


@dataclass
class Episode:
    """One played episode: step infos (reset excluded), and optionally the attention and rendered frames.

    ``attention`` is ``(T, N, N + M)``: the actor's attention of every robot at the observation it acted on;
    ``frames`` holds ``T + 1`` images (the reset state, then every step).
    """

    infos: list[dict[str, Any]]
    attention: np.ndarray | None = None
    frames: list[np.ndarray] = field(default_factory=list)

    def metrics(self, conflict_distance: float = DEFAULT_CONFLICT_DISTANCE) -> EpisodeMetrics:
        return episode_metrics(self.infos, conflict_distance)


def has_attention(model: BaseAlgorithm) -> bool:
    """Whether the model exposes DAIR's ``get_attention`` (DAIR and Attention models)."""
    return callable(getattr(model, "get_attention", None))


def run_episode(
    model: BaseAlgorithm,
    env: gym.Env,
    seed: int | None = None,
    deterministic: bool = True,
    attention: bool = False,
    render: bool = False,
) -> Episode:
    """Play one episode of ``model`` on a single (non-vectorised) env.

    :param attention: record the actor's attention (needs a model with ``get_attention``)
    :param render: record ``env.render()`` frames (needs ``render_mode="rgb_array"``)
    """
    if attention and not has_attention(model):
        raise ValueError(f"{type(model).__name__} has no attention (only DAIR / Attention models have one)")
    if render and env.render_mode != "rgb_array":
        raise ValueError(f"rendering frames needs an env made with render_mode='rgb_array', got {env.render_mode!r}")
    observation, _ = env.reset(seed=seed)
    episode = Episode(infos=[])
    alphas = []
    if render:
        episode.frames.append(env.render())
    done = False
    while not done:
        if attention:
            alphas.append(model.get_attention(observation)[0])  # type: ignore[attr-defined]
        action, _ = model.predict(observation, deterministic=deterministic)
        observation, _, terminated, truncated, info = env.step(action)
        episode.infos.append(info)
        if render:
            episode.frames.append(env.render())
        done = terminated or truncated
    if attention:
        episode.attention = np.stack(alphas)
    return episode


def evaluate_episodes(
    model: BaseAlgorithm,
    env: gym.Env,
    n_episodes: int = 50,
    seed: int | None = 0,
    deterministic: bool = True,
    conflict_distance: float = DEFAULT_CONFLICT_DISTANCE,
    progress_bar: bool = False,
    description: str = "evaluation",
) -> list[EpisodeMetrics]:
    """The metrics of ``n_episodes`` episodes, in order.

    :param model: any SB3 model whose observation space matches ``env``
    :param env: a (single, non-vectorised) bimanual_gym env
    :param n_episodes: number of episodes
    :param seed: seed of the first episode (episode ``k`` uses ``seed + k``); ``None`` for unseeded resets
    :param deterministic: use the deterministic action
    :param conflict_distance: see :func:`bimanual_gym.metrics.episode_metrics`
    :param progress_bar: show a tqdm bar
    :param description: label of the progress bar
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    return [
        run_episode(model, env, None if seed is None else seed + k, deterministic).metrics(conflict_distance)
        for k in tqdm(range(n_episodes), disable=not progress_bar, desc=description, unit="episode")
    ]


def evaluate_bimanual(
    model: BaseAlgorithm, env: gym.Env, n_episodes: int = 50, **kwargs: Any
) -> dict[str, float | int]:
    """Run ``n_episodes`` episodes and return :func:`bimanual_gym.metrics.summarize` of them (``kwargs``: those of
    :func:`evaluate_episodes`: ``seed``, ``deterministic``, ``conflict_distance``, ``progress_bar``)."""
    return summarize(evaluate_episodes(model, env, n_episodes, **kwargs))
