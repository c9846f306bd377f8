"""The study file: its schema, its validation, and the grid of runs it declares.

A study file is YAML read with ``yaml.safe_load`` (nothing in it is evaluated) and checked completely against the
schema below before any work starts: unknown keys, wrong types and out-of-range values are reported together, each
with its path in the file (``tasks.door.budget: must be an int >= 1, got -5``). See ``studies/cpu_repro.yaml`` for a
commented example.

A study may ``extends: other.yaml`` (a path relative to its own file) to state only what differs from another
study: the ``training``, ``evaluation`` and ``resources`` blocks are merged key by key, every other key it gives
replaces the other study's. It must have its own ``name``; ``output_dir``, ``planned_tests`` and ``continues`` are
never taken over, so that it neither writes into the other study's results nor inherits hypotheses fixed for other
runs, nor continues other runs.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from bimanual_gym.configs import CONFIGS, OBJECT_COUNT_CONFIGS
from bimanual_gym.metrics import CRITERIA
from bimanual_gym.rewards import REWARD_TYPES

#: algorithms a method may use: ``dair`` (DAIR and Attention: sb3_dair.SAC + DairPolicy), ``sac`` (stock SB3 SAC,
#: MultiInputPolicy), ``per_agent_sac`` (sb3_dair.SAC + PerAgentMlpPolicy), ``maddpg`` (sb3_dair.MADDPG)
ALGOS = ("dair", "sac", "per_agent_sac", "maddpg")
#: algorithms whose weights carry over across object counts (curriculum stages, transfer evaluation)
TRANSFERABLE_ALGOS = ("dair",)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


class StudyError(ValueError):
    """An invalid study file; the message lists every problem found."""


# -- value checkers: each returns the normalised value or raises ValueError with the reason -------------------------


def _int(minimum: int = 0) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ValueError(f"must be an int >= {minimum}, got {value!r}")
        return value

    return check


def _float(minimum: float, maximum: float = math.inf, open_min: bool = False) -> Callable[[Any], float]:
    def check(value: Any) -> float:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        ok = ok and (value > minimum if open_min else value >= minimum) and value <= maximum
        if not ok:
            low = f"> {minimum}" if open_min else f">= {minimum}"
            high = "" if maximum == math.inf else f" and <= {maximum}"
            raise ValueError(f"must be a number {low}{high}, got {value!r}")
        return float(value)

    return check


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"must be true or false, got {value!r}")
    return value


def _bool_or_auto(value: Any) -> bool | str:
    if not (isinstance(value, bool) or value == "auto"):
        raise ValueError(f"must be true, false or auto, got {value!r}")
    return value


def _choice(*choices: str) -> Callable[[Any], str]:
    def check(value: Any) -> str:
        if value not in choices:
            raise ValueError(f"must be one of {list(choices)}, got {value!r}")
        return value

    return check


def _int_list(minimum: int, allow_empty: bool = False) -> Callable[[Any], list[int]]:
    item = _int(minimum)

    def check(value: Any) -> list[int]:
        if not isinstance(value, list) or (not value and not allow_empty):
            raise ValueError(f"must be a {'' if allow_empty else 'non-empty '}list of ints >= {minimum}, got {value!r}")
        try:
            return [item(v) for v in value]
        except ValueError:
            raise ValueError(f"must be a list of ints >= {minimum}, got {value!r}") from None

    return check


def _name(value: Any) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise ValueError(f"must be a name of letters, digits, '_', '.', '-' (at most 64), got {value!r}")
    return value


# -- schema ---------------------------------------------------------------------------------------------------------

#: training hyper-parameters shared by every method (a method may override them in its ``training`` block)
TRAINING_FIELDS: dict[str, Callable[[Any], Any]] = {
    "n_envs": _int(1),
    "learning_rate": _float(0, open_min=True),
    "buffer_size": _int(1),
    "batch_size": _int(1),
    "gamma": _float(0, 1),
    "tau": _float(0, 1, open_min=True),
    "learning_starts": _int(0),
    "train_freq": _int(1),
    "gradient_steps": _int(1),
    "her_n_sampled_goal": _int(0),
    "fused_adam": _bool,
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
    "dair": {"dair_coef": (_float(0), 0.05), "embed_dim": (_int(1), 64), "share_encoders": (_bool, False)},
    "sac": {"net_arch": (_int_list(1), [256, 256])},
    "per_agent_sac": {"net_arch": (_int_list(1), [256, 256])},
    "maddpg": {
        "net_arch": (_int_list(1), [256, 256]),
        "exploration_noise_std": (_float(0), 0.1),
        "n_critics": (_int(1), 1),
        "other_actions": (_choice("buffer", "current"), "buffer"),
    },
}
RESOURCES_FIELDS: dict[str, tuple[Callable[[Any], Any], Any]] = {
    "num_cpus": (_int(1), 2),
    "cpus_per_run": (_float(0, open_min=True), 1.0),
    "torch_threads": (_int(1), 1),
    "gpus_per_run": (_float(0), 0.0),
    "device": (_choice("cpu", "cuda", "auto"), "cpu"),
    # How the step runs, not what it computes (the same maths in another float order, as with torch_threads): not
    # part of a run's settings, so runs recorded before it existed resume and count as they are.
    "compile": (_bool_or_auto, "auto"),
}
EVALUATION_FIELDS: dict[str, tuple[Callable[[Any], Any], Any]] = {
    "episodes": (_int(1), 50),
    "deterministic": (_bool, True),
    "seed": (_int(0), 100_000),
    "curve_every": (_int(1), 10_000),
    "curve_episodes": (_int(1), 10),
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

    def env(self, n_objects: int | None = None) -> tuple[str, dict[str, Any]]:
        """Env ID and ``gym.make`` kwargs, with ``n_objects`` objects (default: the task's)."""
        from bimanual_gym.configs import config_kwargs

        env_id, kwargs = config_kwargs(self.config, n_objects if n_objects is not None else self.n_objects)
        if self.reward_type is not None:
            kwargs = {**kwargs, "reward_type": self.reward_type}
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
        return {
            "task": {key: task[key] for key in task_keys},
            "algo": self.method.algo,
            "method": self.method.settings,
            "training": self.training,
            "input_scale": self.study.input_scale,
            "evaluation": self.evaluation,
            "seed": self.seed,
        }


# -- validation -----------------------------------------------------------------------------------------------------


class _Checker:
    """Collects every problem of a study file with its path in the file."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def mapping(self, value: Any, path: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.problems.append(f"{path}: must be a mapping, got {type(value).__name__}")
            return {}
        return value

    def fields(self, block: dict[str, Any], spec: dict[str, tuple[Callable, Any]], path: str) -> dict[str, Any]:
        """``block`` checked against ``spec`` (key -> (check, default)), defaults filled in; unknown keys reported."""
        self.unknown(block, spec, path)
        return {key: self.value(block[key], check, f"{path}.{key}") if key in block else default
                for key, (check, default) in spec.items()}  # fmt: skip

    def value(self, value: Any, check: Callable[[Any], Any], path: str) -> Any:
        try:
            return check(value)
        except ValueError as error:
            self.problems.append(f"{path}: {error}")
            return None

    def unknown(self, block: dict[str, Any], allowed: Any, path: str) -> None:
        for key in block:
            if key not in allowed:
                self.problems.append(f"{path}: unknown key {key!r} (allowed: {sorted(allowed)})")


def parse_study(content: Any, source: str = "<study>") -> Study:
    """Validate the parsed YAML ``content`` of a study file; :class:`StudyError` lists every problem."""
    checker = _Checker()
    top = checker.mapping(content, "study")
    allowed = {"name", "output_dir", "seeds", "input_scale", "checkpoint_every", "keep_checkpoints", "continues",
               "training", "evaluation", "resources", "methods", "tasks", "planned_tests"}  # fmt: skip
    checker.unknown(top, allowed, "study")
    for key in ("name", "seeds", "methods", "tasks"):
        if key not in top:
            checker.problems.append(f"study: missing required key {key!r}")
    name = checker.value(top.get("name", "study"), _name, "name")
    output_dir = top.get("output_dir", f"results/{name}")
    if not isinstance(output_dir, str) or not output_dir:
        checker.problems.append(f"output_dir: must be a non-empty path string, got {output_dir!r}")
    seeds = checker.value(top.get("seeds", [0]), _int_list(0), "seeds") or []
    if len(set(seeds)) != len(seeds):
        checker.problems.append(f"seeds: must be distinct, got {seeds}")
    input_scale = checker.value(top.get("input_scale", 10.0), _float(0, open_min=True), "input_scale")
    checkpoint_every = checker.value(top.get("checkpoint_every", 10_000), _int(1), "checkpoint_every")
    keep_checkpoints = checker.value(top.get("keep_checkpoints", False), _bool, "keep_checkpoints")
    training_spec = {key: (check, TRAINING_DEFAULTS[key]) for key, check in TRAINING_FIELDS.items()}
    training = checker.fields(checker.mapping(top.get("training"), "training"), training_spec, "training")
    evaluation = checker.fields(checker.mapping(top.get("evaluation"), "evaluation"), EVALUATION_FIELDS, "evaluation")
    resources = checker.fields(checker.mapping(top.get("resources"), "resources"), RESOURCES_FIELDS, "resources")

    methods: dict[str, Method] = {}
    for method_name, raw in checker.mapping(top.get("methods"), "methods").items():
        path = f"methods.{method_name}"
        checker.value(method_name, _name, path)
        block = dict(checker.mapping(raw, path))
        algo = checker.value(block.pop("algo", None), _choice(*ALGOS), f"{path}.algo")
        overrides = checker.mapping(block.pop("training", None), f"{path}.training")
        checker.unknown(overrides, TRAINING_FIELDS, f"{path}.training")
        method_training = {key: checker.value(value, TRAINING_FIELDS[key], f"{path}.training.{key}")
                           for key, value in overrides.items() if key in TRAINING_FIELDS}  # fmt: skip
        if algo is None:
            continue
        settings = checker.fields(block, METHOD_FIELDS[algo], path)
        methods[method_name] = Method(method_name, algo, settings, method_training)
    if "methods" in top and not methods and not checker.problems:
        checker.problems.append("methods: must declare at least one method")

    tasks: dict[str, Task] = {}
    for task_name, raw in checker.mapping(top.get("tasks"), "tasks").items():
        path = f"tasks.{task_name}"
        checker.value(task_name, _name, path)
        task = _parse_task(checker, task_name, checker.mapping(raw, path), path)
        if task is not None:
            tasks[task_name] = task
    if "tasks" in top and not tasks and not checker.problems:
        checker.problems.append("tasks: must declare at least one task")
    for task in tasks.values():
        for method in methods.values():
            for key in sorted(task.training.keys() & method.training.keys()):
                checker.problems.append(f"tasks.{task.name}.training.{key}: method {method.name!r} sets it too "
                                        f"(methods.{method.name}.training.{key}): set it in one place")  # fmt: skip
            n_envs = {**training, **method.training}["n_envs"]
            if task.demonstrations and n_envs and task.demonstrations % n_envs:
                checker.problems.append(
                    f"tasks.{task.name}.demonstrations: must be a multiple of n_envs ({n_envs} for method "
                    f"{method.name!r}: the envs run whole episodes side by side), got {task.demonstrations}"
                )

    # names as declared, so that a method or task with problems of its own is not reported again here
    declared = {key: list(top[key]) if isinstance(top.get(key), dict) else [] for key in ("methods", "tasks")}
    planned_tests = tuple(
        _parse_planned_test(
            checker, test_name, checker.mapping(raw, f"planned_tests.{test_name}"), declared, seeds, tasks, methods
        )
        for test_name, raw in checker.mapping(top.get("planned_tests"), "planned_tests").items()
    )

    run_keys = {f"{task}/{method}/seed{seed}" for task in declared["tasks"] for method in declared["methods"]
                for seed in seeds}  # fmt: skip
    continues = {}
    for key, folder in checker.mapping(top.get("continues"), "continues").items():
        if key not in run_keys:
            checker.problems.append(f"continues.{key}: not a run of this study (task/method/seed<k>)")
        elif not isinstance(folder, str) or not folder:
            checker.problems.append(f"continues.{key}: must be the path of a run folder, got {folder!r}")
        else:
            continues[key] = folder

    if checker.problems:
        raise StudyError(f"{source}: invalid study file:\n  " + "\n  ".join(checker.problems))
    return Study(name, output_dir, tuple(seeds), input_scale, checkpoint_every, training, evaluation, resources,
                 methods, tasks, planned_tests, keep_checkpoints, continues)  # fmt: skip


def _parse_planned_test(
    checker: _Checker,
    name: str,
    block: dict[str, Any],
    declared: dict[str, list[str]],
    seeds: list[int],
    tasks: dict[str, Task],
    methods: dict[str, Method],
) -> PlannedTest:
    path = f"planned_tests.{name}"
    checker.value(name, _name, path)
    checker.unknown(block, {"task", "metric", "greater", "than", "seeds", "level", "evaluated_on"}, path)
    for key in ("task", "metric", "greater", "than"):
        if key not in block:
            checker.problems.append(f"{path}: missing required key {key!r}")
    task = checker.value(block["task"], _choice(*declared["tasks"]), f"{path}.task") if "task" in block else None
    metric = checker.value(block["metric"], _choice(*CRITERIA), f"{path}.metric") if "metric" in block else None
    greater, than = (checker.value(block[key], _choice(*declared["methods"]), f"{path}.{key}") if key in block else None
                     for key in ("greater", "than"))  # fmt: skip
    if greater is not None and greater == than:
        checker.problems.append(f"{path}: 'greater' and 'than' must be two different methods, got {greater!r} twice")
    test_seeds = checker.value(block.get("seeds", list(seeds)), _int_list(0), f"{path}.seeds") or []
    if set(test_seeds) - set(seeds) or len(set(test_seeds)) != len(test_seeds):
        checker.problems.append(f"{path}.seeds: must be distinct seeds of the study ({seeds}), got {test_seeds}")
    level = checker.value(block.get("level", 0.05), _float(0, 1, open_min=True), f"{path}.level")
    evaluated_on = None
    if "evaluated_on" in block and task in tasks:
        counts = list(tasks[task].transfer_n_objects)
        evaluated_on = checker.value(block["evaluated_on"], _int(1), f"{path}.evaluated_on")
        if evaluated_on is not None and evaluated_on not in counts:
            checker.problems.append(f"{path}.evaluated_on: must be one of task {task!r}'s transfer_n_objects "
                                    f"{counts}, got {evaluated_on!r}")  # fmt: skip
            evaluated_on = None
        untransferable = [key for key in (greater, than) if key in methods and not methods[key].transferable]
        if untransferable:
            checker.problems.append(f"{path}.evaluated_on: method(s) {untransferable} cannot be evaluated on another "
                                    "object count (their networks are sized for the task's)")  # fmt: skip
    return PlannedTest(name, task, metric, greater, than, tuple(test_seeds), level, evaluated_on)


def _parse_task(checker: _Checker, name: str, block: dict[str, Any], path: str) -> Task | None:
    allowed = {"config", "n_objects", "budget", "curriculum", "transfer_n_objects", "reward_type", "demonstrations",
               "training", "curve_every", "checkpoint_every"}  # fmt: skip
    checker.unknown(block, allowed, path)
    schedule = checker.mapping(block.get("training"), f"{path}.training")
    checker.unknown(schedule, SCHEDULE_FIELDS, f"{path}.training")
    training = {key: checker.value(value, TRAINING_FIELDS[key], f"{path}.training.{key}")
                for key, value in schedule.items() if key in SCHEDULE_FIELDS}  # fmt: skip
    curve_every, checkpoint_every = (checker.value(block[key], _int(1), f"{path}.{key}") if key in block else None
                                     for key in ("curve_every", "checkpoint_every"))  # fmt: skip
    config = checker.value(block.get("config"), _choice(*CONFIGS), f"{path}.config")
    reward_type = None
    if "reward_type" in block:
        reward_type = checker.value(block["reward_type"], _choice(*REWARD_TYPES), f"{path}.reward_type")
    budget = checker.value(block.get("budget"), _int(1), f"{path}.budget")
    demonstrations = checker.value(block.get("demonstrations", 0), _int(0), f"{path}.demonstrations")
    takes_objects = config in OBJECT_COUNT_CONFIGS
    n_objects = None
    if "n_objects" in block:
        n_objects = checker.value(block["n_objects"], _int(1), f"{path}.n_objects")
        if config is not None and not takes_objects:
            checker.problems.append(f"{path}.n_objects: configuration {config!r} has a fixed number of objects")
    elif takes_objects:
        checker.problems.append(f"{path}: missing required key 'n_objects' (configuration {config!r} takes one)")
    stages: list[Stage] = []
    raw_stages = block.get("curriculum") or []
    if not isinstance(raw_stages, list):
        checker.problems.append(f"{path}.curriculum: must be a list of {{n_objects, steps}} stages")
        raw_stages = []
    for index, raw in enumerate(raw_stages):
        stage_path = f"{path}.curriculum[{index}]"
        stage_spec = {"n_objects": (_int(1), None), "steps": (_int(1), None)}
        stage = checker.fields(checker.mapping(raw, stage_path), stage_spec, stage_path)
        if stage["n_objects"] is None or stage["steps"] is None:
            checker.problems.append(f"{stage_path}: needs n_objects and steps (ints >= 1)")
            continue
        stages.append(Stage(**stage))
    if stages:
        if not takes_objects:
            checker.problems.append(f"{path}.curriculum: configuration {config!r} has a fixed number of objects")
        if stages[-1].n_objects != n_objects:
            checker.problems.append(f"{path}.curriculum: the last stage must have the task's n_objects ({n_objects})")
        if budget is not None and sum(stage.steps for stage in stages) != budget:
            checker.problems.append(
                f"{path}.curriculum: the stages' steps add up to {sum(s.steps for s in stages)}, not the budget "
                f"{budget} (every method gets the same number of env steps)"
            )
    transfer = checker.value(block.get("transfer_n_objects", []), _int_list(1, allow_empty=True),
                             f"{path}.transfer_n_objects") or []  # fmt: skip
    if transfer and not takes_objects:
        checker.problems.append(f"{path}.transfer_n_objects: configuration {config!r} has a fixed number of objects")
    if config is None or budget is None:
        return None
    return Task(name, config, n_objects, budget, tuple(stages), tuple(transfer), reward_type, demonstrations or 0,
                training, curve_every, checkpoint_every)  # fmt: skip


#: blocks that a study which ``extends`` another merges key by key; its other keys replace the other study's
MERGED_BLOCKS = ("training", "evaluation", "resources")
#: keys a study never takes over from the study it extends
NOT_EXTENDED = ("name", "output_dir", "planned_tests", "continues")


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (``yaml.safe_load``; nothing in it is evaluated), with the studies it
    ``extends``."""
    return parse_study(_read_extended(Path(path), ()), str(path))


def _read_extended(path: Path, chain: tuple[Path, ...]) -> Any:
    """The content of the study file at ``path`` with the study it extends merged in; ``chain``: the files that
    extend it, to refuse a cycle."""
    try:
        content = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        where = f" (extended by {chain[-1]})" if chain else ""
        raise StudyError(f"study file not found: {path}{where}") from None
    except yaml.YAMLError as error:
        raise StudyError(f"{path}: not valid YAML: {error}") from error
    if not isinstance(content, dict) or "extends" not in content:
        return content
    content = dict(content)
    base_name = content.pop("extends")
    if not isinstance(base_name, str) or not base_name:
        raise StudyError(f"{path}: extends: must be the path of another study file, got {base_name!r}")
    if "name" not in content:
        raise StudyError(f"{path}: a study that extends another needs its own 'name' (and writes to results/<name>)")
    base_path = path.parent / base_name
    if base_path.resolve() in {p.resolve() for p in (*chain, path)}:
        cycle = " -> ".join(str(p) for p in (*chain, path, base_path))
        raise StudyError(f"{path}: extends: the studies extend each other in a cycle: {cycle}")
    base = _read_extended(base_path, (*chain, path))
    if not isinstance(base, dict):
        raise StudyError(f"{base_path}: must be a mapping to be extended by {path}, got {type(base).__name__}")
    merged = {key: value for key, value in base.items() if key not in NOT_EXTENDED}
    for key, value in content.items():
        both_mappings = isinstance(value, dict) and isinstance(merged.get(key), dict)
        merged[key] = {**merged[key], **value} if key in MERGED_BLOCKS and both_mappings else value
    return merged
