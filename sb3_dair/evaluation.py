"""Deterministic evaluation episodes of any SB3 model on a bimanual_gym env, scored with the paper's criteria.

- :func:`load_model` loads a saved model of any supported algorithm (detected from the zip), full or slim, without
  running code from the file, onto the env's object count through :func:`sb3_dair.transfer` for DAIR models, with
  its run's VecNormalize statistics, and with clear errors for missing, corrupt or unfit models and models of
  another task.
- :func:`run_episode` plays one episode and keeps its step infos, and optionally the attention of a DAIR model and the
  rendered frames (for heatmaps and videos).
- :func:`evaluate_episodes` / :func:`evaluate_bimanual` score episodes with :mod:`bimanual_gym.metrics`.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize
from tqdm import tqdm

from bimanual_gym.metrics import DEFAULT_CONFLICT_DISTANCE, EpisodeMetrics, episode_metrics, summarize
from sb3_dair.tools.algorithms import ALGORITHMS, algorithm_class
from sb3_dair.tools.model_files import UntrustedModelError
from sb3_dair.tools.model_zip import ModelFile
from sb3_dair.tools.run_files import find_vecnormalize, load_vecnormalize
from sb3_dair.tools.task_record import check_task


def read_model_data(path: str | os.PathLike | ModelFile) -> dict[str, Any]:
    """The saved spaces of a model (rebuilt without reading any pickle), with ``algo`` (the detected algorithm or
    ``None``), ``policy_module``, ``kind`` (``"full"`` or ``"slim"``) and ``raw`` (the zip's JSON data as stored)
    added: a summary of :class:`~sb3_dair.tools.model_zip.ModelFile`.

    :raises FileNotFoundError: no such file
    :raises ValueError: the file is not an SB3 model zip (corrupt, truncated, or another kind of file), or its spaces
        cannot be rebuilt without their pickles (:class:`~sb3_dair.tools.model_files.UntrustedModelError`)
    """
    file = ModelFile.open(path)
    return {
        "observation_space": file.observation_space,
        "action_space": file.action_space,
        "algo": file.algo,
        "policy_module": file.policy_module,
        "kind": file.kind,
        "raw": file.raw,
    }


def _space_mismatch(name: str, model_space: gym.Space, env_space: gym.Space) -> str:
    return f"{name}: model {model_space}, env {env_space}"


class NormalizedModel:
    """A model that normalises its observations with its run's ``VecNormalize`` statistics before acting, for
    evaluation on a plain (non-``VecNormalize``) env: ``predict`` and ``get_attention`` take the env's raw
    observations; every other attribute is the model's."""

    def __init__(self, model: BaseAlgorithm, statistics: VecNormalize):
        self.model, self.statistics = model, statistics

    def predict(self, observation: Any, *args: Any, **kwargs: Any) -> Any:
        return self.model.predict(self.statistics.normalize_obs(observation), *args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        attribute = getattr(self.model, name)
        if name == "get_attention":
            return lambda observation, *args, **kwargs: attribute(
                self.statistics.normalize_obs(observation), *args, **kwargs
            )
        return attribute


def statistics_fit(statistics: VecNormalize, observation_space: gym.Space) -> bool:
    """Whether VecNormalize statistics apply to ``observation_space``: the normalised keys (all of them, or those of
    ``norm_obs_keys``) have the same spaces."""
    if not statistics.norm_obs:
        return True
    if isinstance(observation_space, gym.spaces.Dict) and isinstance(statistics.observation_space, gym.spaces.Dict):
        keys = statistics.norm_obs_keys or list(observation_space.spaces)
        return all(
            key in observation_space.spaces and statistics.observation_space[key] == observation_space[key]
            for key in keys
        )
    return statistics.observation_space == observation_space


def load_model(
    path: str | os.PathLike | ModelFile,
    env: gym.Env,
    algo: str = "auto",
    device: str = "cpu",
    trust_model: bool = False,
    allow_other_task: bool = False,
) -> tuple[BaseAlgorithm, str, bool]:
    """Load a saved model for evaluation on ``env``, without running code from the file.

    The zip is read once (:class:`~sb3_dair.tools.model_zip.ModelFile`), full or slim (policy-only, see
    :mod:`sb3_dair.tools.slim_model`: a slim file's model acts the same and refuses to train). No pickle of the zip
    is read unless ``trust_model`` (:mod:`sb3_dair.tools.model_files`). A DAIR model saved
    with another number of objects is loaded through :func:`sb3_dair.transfer`; every other model must have been
    trained on exactly the env's observation and action spaces. A model that records another task than the env's is
    refused unless ``allow_other_task``. When the model's run normalised its observations (``VecNormalize``), the
    statistics are found beside it (:func:`~sb3_dair.tools.run_files.find_vecnormalize`) and the returned model is
    a :class:`NormalizedModel` that applies them; missing statistics are an error.

    :param path: the model zip (or the :class:`~sb3_dair.tools.model_zip.ModelFile` already read)
    :param env: the (plain, single) env it will run on
    :param algo: an :data:`~sb3_dair.tools.algorithms.ALGORITHMS` name, or ``"auto"`` to detect it from the zip
    :param device: torch device
    :param trust_model: let SB3 unpickle the zip's objects (runs code from the file: only for files you trust)
    :param allow_other_task: run a model trained on another task (same observation layout) anyway
    :return: ``(model, algo, transferred)``
    :raises FileNotFoundError: missing file, or missing VecNormalize statistics
    :raises ValueError: corrupt file, undetectable algorithm, a model that does not fit the env or was trained on
        another task, or one that cannot be loaded without its pickles
    """
    file = ModelFile.open(path)  # read once: every check below and the loading use it
    path = file.path
    if algo == "auto":
        if file.algo is None:
            raise ValueError(
                f"cannot detect the algorithm of {path} (policy class from {file.policy_module!r}); "
                f"pass --algo, one of {sorted(ALGORITHMS)}"
            )
        algo = file.algo
    cls = algorithm_class(algo)
    if file.algo is not None and algorithm_class(file.algo) is not cls:
        raise ValueError(f"cannot load {path} as {cls.__name__} (--algo {algo}): it is a {file.algo} model")
    if file.action_space != env.action_space:
        mismatch = _space_mismatch("action space", file.action_space, env.action_space)
        raise ValueError(f"model {path} does not fit the env: {mismatch}")
    check_task(file.raw, env, path, allow_other_task)
    transferred = file.observation_space != env.observation_space
    if transferred and not ALGORITHMS[file.algo or algo].transfers_object_counts:
        raise ValueError(
            f"model {path} does not fit the env: "
            f"{_space_mismatch('observation space', file.observation_space, env.observation_space)}. "
            "Only DAIR models run on another object count; check --env and --env-kwargs (e.g. n_objects)"
        )
    statistics_path = find_vecnormalize(path, file.raw, env.spec.id if env.spec else None)
    if transferred:
        from sb3_dair.dair.transfer import transfer

        with warnings.catch_warnings():  # the task was checked (and warned about) above
            warnings.filterwarnings("ignore", message=".*does not record the task")
            model = transfer(file, env, device=device, trust_model=trust_model, allow_other_task=True)
    else:
        try:
            model = file.load(cls, env, trust_model=trust_model, device=device)
        except UntrustedModelError:
            raise
        except Exception as error:  # a zip of another algorithm, or unreadable weights
            raise ValueError(f"cannot load {path} as {cls.__name__} (--algo {algo}): {error}") from error
    if statistics_path is not None:
        statistics = load_vecnormalize(statistics_path)
        if not statistics_fit(statistics, env.observation_space):
            raise ValueError(
                f"the VecNormalize statistics {statistics_path} are of another observation space than the env's "
                f"({statistics.observation_space} vs {env.observation_space}): normalised inputs do not transfer to "
                "another object count (normalise only 'robots' with norm_obs_keys to keep them transferable)"
            )
        return NormalizedModel(model, statistics), algo, transferred  # type: ignore[return-value]
    return model, algo, transferred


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
