"""The study's methods as models: every method gets the same training settings, HER and input normalisation."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import stable_baselines3 as sb3
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.type_aliases import GymEnv

from sb3_dair.dair import SAC, DairPolicy
from sb3_dair.maddpg import MADDPG
from sb3_dair.mlp import PerAgentMlpPolicy, ScaledCombinedExtractor
from sb3_dair.study.schema import Method, Study, StudyError, Task
from sb3_dair.tools.task_record import remember_task

#: the class that saves and loads each algorithm's models
ALGORITHM_CLASSES: dict[str, type[BaseAlgorithm]] = {
    "dair": SAC,
    "sac": sb3.SAC,
    "per_agent_sac": SAC,
    "maddpg": MADDPG,
}


def build_model(
    method: Method,
    training: dict[str, Any],
    input_scale: float,
    env: GymEnv,
    seed: int,
    device: str = "cpu",
    compile: bool = False,
) -> BaseAlgorithm:
    """A fresh model of ``method`` on ``env``.

    Shared by every method: the training settings (``training``, see :data:`sb3_dair.study.schema.TRAINING_FIELDS`),
    HER with the ``future`` strategy, and the inputs times ``input_scale`` in the first layer of every network
    (DAIR's :class:`~sb3_dair.dair.policies.EntityExtractor`, :class:`~sb3_dair.mlp.ScaledCombinedExtractor` for the
    MLP methods), never in the env, so HER's goals stay metric.

    :param method: the method (algorithm and its settings)
    :param training: training settings
    :param input_scale: input normalisation factor
    :param env: the (vectorised) training env
    :param seed: the run's seed
    :param device: torch device
    :param compile: the compiled gradient step of :class:`sb3_dair.SAC` (DAIR, Attention, per-agent SAC+MLP; the
        other algorithms have none)
    """
    settings = method.settings
    extractor_kwargs = dict(input_scale=input_scale)
    policy_kwargs: dict[str, Any] = dict(features_extractor_kwargs=extractor_kwargs)
    if training["fused_adam"]:
        policy_kwargs["optimizer_kwargs"] = dict(fused=True)
    common: dict[str, Any] = dict(
        learning_rate=training["learning_rate"],
        buffer_size=training["buffer_size"],
        batch_size=training["batch_size"],
        gamma=training["gamma"],
        tau=training["tau"],
        learning_starts=training["learning_starts"],
        train_freq=training["train_freq"],
        gradient_steps=training["gradient_steps"],
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(
            n_sampled_goal=training["her_n_sampled_goal"],
            goal_selection_strategy="future",
            # a collision penalty makes compute_reward read the step's info (grippers_in_contact) when HER relabels
            copy_info_dict=any(penalty > 0 for penalty in env.get_attr("collision_penalty")),
        ),
        seed=seed,
        device=device,
        verbose=0,
    )
    if method.algo == "dair":
        policy_kwargs.update(embed_dim=settings["embed_dim"], share_encoders=settings["share_encoders"])
        return SAC(DairPolicy, env, dair_coef=settings["dair_coef"], compile=compile, policy_kwargs=policy_kwargs,
                   **common)  # fmt: skip
    policy_kwargs.update(net_arch=list(settings["net_arch"]))
    if method.algo == "per_agent_sac":
        return SAC(PerAgentMlpPolicy, env, compile=compile, policy_kwargs=policy_kwargs, **common)
    policy_kwargs["features_extractor_class"] = ScaledCombinedExtractor
    if method.algo == "sac":
        model = sb3.SAC("MultiInputPolicy", env, policy_kwargs=policy_kwargs, **common)
        remember_task(model)  # stock SAC does not record its task by itself; sb3_dair's algorithms do when saving
        return model
    if method.algo == "maddpg":
        policy_kwargs["n_critics"] = settings["n_critics"]
        return MADDPG(
            "MultiInputPolicy",
            env,
            exploration_noise_std=settings["exploration_noise_std"],
            other_actions=settings["other_actions"],
            policy_kwargs=policy_kwargs,
            **common,
        )
    raise ValueError(f"unknown algorithm {method.algo!r}; choose one of {sorted(ALGORITHM_CLASSES)}")


def demonstrations_misfit(task: Task, stage_steps: int, episode_steps: int) -> str | None:
    """Why ``task``'s demonstrations do not fit in a stage of ``stage_steps`` env steps, or ``None`` if they do."""
    if task.demonstrations * episode_steps <= stage_steps:
        return None
    return (f"tasks.{task.name}.demonstrations: {task.demonstrations} episodes of {episode_steps} steps do not fit in "
            f"the stage's {stage_steps} env steps")  # fmt: skip


def check_study(study: Study) -> None:
    """Build every (task, method) model once on its first stage's env (small buffer), so that a setting the
    algorithm refuses fails here, before any run starts; and check that every stage collects whole episodes before
    its first update (HER samples only from finished episodes) and has room for the task's demonstrations."""
    for task in study.tasks.values():
        for method in study.methods.values():
            training = {**study.training_for(method), "buffer_size": 1_000}
            for number, stage in enumerate(task.stages_for(method), start=1):
                env_id, kwargs = task.env(stage.n_objects)
                env = gym.make(env_id, **kwargs)
                episode_steps = env.unwrapped.max_episode_steps  # type: ignore[attr-defined]
                env.close()
                needed = training["n_envs"] * episode_steps
                misfit = demonstrations_misfit(task, stage.steps, episode_steps)
                if misfit is not None:
                    raise StudyError(f"task {task.name}, method {method.name}, stage {number}: {misfit}")
                if training["learning_starts"] < needed:
                    raise StudyError(
                        f"task {task.name}, method {method.name}, stage {number}: training.learning_starts "
                        f"({training['learning_starts']}) must be at least n_envs x episode length ({needed}): HER "
                        "samples only from finished episodes, and every stage starts with an empty replay buffer"
                    )
            env_id, kwargs = task.env(task.stages_for(method)[0].n_objects)
            env = make_vec_env(env_id, n_envs=1, env_kwargs=kwargs)
            try:
                build_model(method, training, study.input_scale, env, seed=0)
            except Exception as error:
                raise StudyError(f"task {task.name}, method {method.name}: cannot build the model: {error}") from error
            finally:
                env.close()
