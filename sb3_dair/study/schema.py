"""The study file's schema: the keys each block takes with their checks and defaults, and the validated study
(:class:`Study`) with the grid of runs it declares (:class:`RunSpec`).

A study file is YAML; :func:`~sb3_dair.study.validation.load_study` reads and checks it against these tables (see
``studies/cpu_repro.yaml`` for a commented example).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sb3_dair.study.checks import boolean, boolean_or_auto, choice, integer, integer_list, number

#: algorithms a method may use: ``dair`` (DAIR and Attention: sb3_dair.SAC + DairPolicy), ``sac`` (stock SB3 SAC,
#: MultiInputPolicy), ``per_agent_sac`` (sb3_dair.SAC + PerAgentMlpPolicy), ``maddpg`` (sb3_dair.MADDPG)
ALGOS = ("dair", "sac", "per_agent_sac", "maddpg")
#: algorithms whose weights carry over across object counts (curriculum stages, transfer evaluation)
TRANSFERABLE_ALGOS = ("dair",)


class StudyError(ValueError):
    """An invalid study file; the message lists every problem found."""


#: training hyper-parameters shared by every method (a method may override them in its ``training`` block)
TRAINING_FIELDS: dict[str, Callable[[Any], Any]] = {
    "n_envs": integer(1),
    "learning_rate": number(0, open_min=True),
    "buffer_size": integer(1),
    "batch_size": integer(1),
    "gamma": number(0, 1),
    "tau": number(0, 1, open_min=True),
    "learning_starts": integer(0),
    "train_freq": integer(1),
    "gradient_steps": integer(1),
    "her_n_sampled_goal": integer(0),
    "fused_adam": boolean,
}
#: the training keys a task may set (its ``training`` block): its update schedule. A task's budget counts env samples,
#: so two tasks that differ only in their schedule (updates per sample, and the buffer that holds as many samples)
#: compare schedules at equal updates; everything else is a method's or the study's.
SCHEDULE_FIELDS = ("buffer_size", "train_freq", "gradient_steps")
TRAINING_DEFAULTS: dict[str, Any] = dict(
    n_envs=4,
    learning_rate=1e-3,
    buffer_size=200_000,
    batch_size=256,
    gamma=0.98,
    tau=0.05,
    learning_starts=1_000,
    train_freq=1,
    gradient_steps=2,
    her_n_sampled_goal=4,
    fused_adam=True,
)
#: method keys per algorithm (besides ``algo`` and ``training``), with their checks and defaults
METHOD_FIELDS: dict[str, dict[str, tuple[Callable[[Any], Any], Any]]] = {
    "dair": {"dair_coef": (number(0), 0.05), "embed_dim": (integer(1), 64), "share_encoders": (boolean, False)},
    "sac": {"net_arch": (integer_list(1), [256, 256])},
    "per_agent_sac": {"net_arch": (integer_list(1), [256, 256])},
    "maddpg": {
        "net_arch": (integer_list(1), [256, 256]),
        "exploration_noise_std": (number(0), 0.1),
        "n_critics": (integer(1), 1),
        "other_actions": (choice("buffer", "current"), "buffer"),
    },
}
RESOURCES_FIELDS: dict[str, tuple[Callable[[Any], Any], Any]] = {
    "num_cpus": (integer(1), 2),
    "cpus_per_run": (number(0, open_min=True), 1.0),
    "torch_threads": (integer(1), 1),
    "gpus_per_run": (number(0), 0.0),
    "device": (choice("cpu", "cuda", "auto"), "cpu"),
    # How the step runs, not what it computes (the same maths in another float order, as with torch_threads): not
    # part of a run's settings, so runs recorded before it existed resume and count as they are.
    "compile": (boolean_or_auto, "auto"),
}
EVALUATION_FIELDS: dict[str, tuple[Callable[[Any], Any], Any]] = {
    "episodes": (integer(1), 50),
    "deterministic": (boolean, True),
    "seed": (integer(0), 100_000),
    "curve_every": (integer(1), 10_000),
    "curve_episodes": (integer(1), 10),
}


@dataclasses.dataclass(frozen=True)
class Method:
    """One method of the study: an algorithm and its settings (:data:`METHOD_FIELDS`) and training overrides."""

    name: str
    algo: str
    settings: dict[str, Any]
    training: dict[str, Any]

    @property
    def transferable(self) -> bool:
        return self.algo in TRANSFERABLE_ALGOS


@dataclasses.dataclass(frozen=True)
class Stage:
    """A curriculum stage: ``steps`` env steps on the task with ``n_objects`` objects (``None``: the configuration's
    fixed count)."""

    n_objects: int | None
    steps: int


@dataclasses.dataclass(frozen=True)
class Task:
    """One task: a configuration of :mod:`bimanual_gym.configs`, its budget, curriculum and transfer evaluations.

    ``curriculum`` stages apply to the methods whose weights carry across object counts; the others train on the
    target count for the whole ``budget`` (the stages' steps add up to it). ``reward_type`` replaces the
    configuration's training reward (``None``: keep it); success, and so every criterion, does not depend on it.
    ``collision_penalty`` is subtracted from the training reward on every step where the two grippers touch (the
    paper's Table 2 ablation: 1.0; ``0.0``, the default: none); HER then keeps each step's info to recompute it.
    ``demonstrations`` episodes of the task's scripted two-robot controller start each stage's replay buffer
    (:func:`~sb3_dair.common.demonstrations.add_scripted_demonstrations`); their env steps count in the stage's
    budget. The paper uses none (``0``, the default). ``training`` sets the task's update schedule
    (:data:`SCHEDULE_FIELDS`, over the study's training settings; a method may not set the same keys), and
    ``curve_every`` and ``checkpoint_every`` its env steps between learning-curve points and between checkpoints
    (``None``: the study's), so that a schedule with more samples per update gets its points and checkpoints at the
    same updates and minutes.
    """

    name: str
    config: str
    n_objects: int | None
    budget: int
    curriculum: tuple[Stage, ...]
    transfer_n_objects: tuple[int, ...]
    reward_type: str | None = None
    demonstrations: int = 0
    training: dict[str, Any] = dataclasses.field(default_factory=dict)
    curve_every: int | None = None
    checkpoint_every: int | None = None
    collision_penalty: float = 0.0

    def env(self, n_objects: int | None = None) -> tuple[str, dict[str, Any]]:
        """Env ID and ``gym.make`` kwargs, with ``n_objects`` objects (default: the task's)."""
        from bimanual_gym.configs import config_kwargs

        env_id, kwargs = config_kwargs(self.config, n_objects if n_objects is not None else self.n_objects)
        if self.reward_type is not None:
            kwargs = {**kwargs, "reward_type": self.reward_type}
        if self.collision_penalty > 0:
            kwargs = {**kwargs, "collision_penalty": self.collision_penalty}
        return env_id, kwargs

    def stages_for(self, method: Method) -> tuple[Stage, ...]:
        """The stages ``method`` trains through: the curriculum, or the whole budget on the target task."""
        if self.curriculum and method.transferable:
            return self.curriculum
        return (Stage(self.n_objects, self.budget),)


@dataclasses.dataclass(frozen=True)
class PlannedTest:
    """A comparison fixed in the study file before its runs: is ``metric`` of method ``greater`` above that of method
    ``than`` on ``task``, over the runs of ``seeds``, at ``level``? (:mod:`sb3_dair.study.planned_tests` tests it.)
    With ``evaluated_on``, the metric is that of the final models evaluated with that many objects (one of the task's
    ``transfer_n_objects``); without it, on the task they were trained for."""

    name: str
    task: str
    metric: str
    greater: str
    than: str
    seeds: tuple[int, ...]
    level: float
    evaluated_on: int | None = None


@dataclasses.dataclass(frozen=True)
class Study:
    """A validated study: tasks x methods x seeds, shared training settings, evaluation protocol and resources."""

    name: str
    output_dir: str
    seeds: tuple[int, ...]
    input_scale: float
    checkpoint_every: int
    training: dict[str, Any]
    evaluation: dict[str, Any]
    resources: dict[str, Any]
    methods: dict[str, Method]
    tasks: dict[str, Task]
    planned_tests: tuple[PlannedTest, ...] = ()
    #: a finished run keeps its checkpoints (the local ``checkpoint/`` and the committed ``resume.ckpt``), so that a
    #: longer study can continue it where it stopped
    keep_checkpoints: bool = False
    #: runs that go on from a run of another study (``"task/method/seed<k>"`` -> that run's folder) instead of
    #: starting afresh; see :func:`sb3_dair.study.run.execute_run`
    continues: dict[str, str] = dataclasses.field(default_factory=dict)

    def runs(self) -> list[RunSpec]:
        """Every run of the grid, in task, method, seed order."""
        return [
            RunSpec(self, task, method, seed)
            for task in self.tasks.values()
            for method in self.methods.values()
            for seed in self.seeds
        ]

    def training_for(self, method: Method) -> dict[str, Any]:
        """The study's training settings with ``method``'s overrides; a run's also have its task's schedule
        (:attr:`RunSpec.training`), which changes no check made on a model built with these."""
        return {**self.training, **method.training}


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of the grid."""

    study: Study
    task: Task
    method: Method
    seed: int

    @property
    def key(self) -> str:
        return f"{self.task.name}/{self.method.name}/seed{self.seed}"

    def directory(self, output_dir: str | Path) -> Path:
        return Path(output_dir) / "runs" / self.task.name / self.method.name / f"seed{self.seed}"

    @property
    def continues_from(self) -> Path | None:
        """The folder of the other study's run this run goes on from, if the study names one."""
        source = self.study.continues.get(self.key)
        return None if source is None else Path(source)

    @property
    def training(self) -> dict[str, Any]:
        """The run's training settings: the study's, with the task's schedule and the method's overrides."""
        return {**self.study.training, **self.task.training, **self.method.training}

    @property
    def evaluation(self) -> dict[str, Any]:
        """The run's evaluation protocol: the study's, with the task's ``curve_every`` if it has one."""
        if self.task.curve_every is None:
            return self.study.evaluation
        return {**self.study.evaluation, "curve_every": self.task.curve_every}

    @property
    def checkpoint_every(self) -> int:
        """Env steps between the run's checkpoints: its task's, else the study's."""
        return self.study.checkpoint_every if self.task.checkpoint_every is None else self.task.checkpoint_every

    def settings(self) -> dict[str, Any]:
        """Everything the run's result depends on (JSON-like): stored with its checkpoints and result, so that a
        run is never resumed or skipped under settings that changed since it started."""
        task = dataclasses.asdict(self.task)
        task_keys = ["config", "n_objects", "budget", "curriculum", "transfer_n_objects"]
        if self.task.reward_type is not None:  # absent otherwise: runs recorded before the key existed stay valid
            task_keys.append("reward_type")
        if self.task.demonstrations:  # likewise
            task_keys.append("demonstrations")
        if self.task.collision_penalty > 0:  # likewise
            task_keys.append("collision_penalty")
        return {
            "task": {key: task[key] for key in task_keys},
            "algo": self.method.algo,
            "method": self.method.settings,
            "training": self.training,
            "input_scale": self.study.input_scale,
            "evaluation": self.evaluation,
            "seed": self.seed,
        }
