"""Reading and checking a study file against the schema (:mod:`sb3_dair.study.schema`).

A study file is YAML read with ``yaml.safe_load`` (nothing in it is evaluated) and checked completely against the
schema before any work starts: unknown keys, wrong types and out-of-range values are reported together, each
with its path in the file (``tasks.door.budget: must be an int >= 1, got -5``). See ``studies/cpu_repro.yaml`` for a
commented example.

A study may ``extends: other.yaml`` (a path relative to its own file) to state only what differs from another
study: the ``training``, ``evaluation`` and ``resources`` blocks are merged key by key, every other key it gives
replaces the other study's. It must have its own ``name``; ``output_dir``, ``planned_tests`` and ``continues`` are
never taken over, so that it neither writes into the other study's results nor inherits hypotheses fixed for other
runs, nor continues other runs.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from bimanual_gym.configs import CONFIGS, OBJECT_COUNT_CONFIGS
from bimanual_gym.metrics import CRITERIA
from bimanual_gym.rewards import REWARD_TYPES
from sb3_dair.study.checks import boolean, choice, integer, integer_list, name_of, number
from sb3_dair.study.schema import (
    ALGOS,
    EVALUATION_FIELDS,
    METHOD_FIELDS,
    RESOURCES_FIELDS,
    SCHEDULE_FIELDS,
    TRAINING_DEFAULTS,
    TRAINING_FIELDS,
    Method,
    PlannedTest,
    Stage,
    Study,
    StudyError,
    Task,
)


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
    name = checker.value(top.get("name", "study"), name_of, "name")
    output_dir = top.get("output_dir", f"results/{name}")
    if not isinstance(output_dir, str) or not output_dir:
        checker.problems.append(f"output_dir: must be a non-empty path string, got {output_dir!r}")
    seeds = checker.value(top.get("seeds", [0]), integer_list(0), "seeds") or []
    if len(set(seeds)) != len(seeds):
        checker.problems.append(f"seeds: must be distinct, got {seeds}")
    input_scale = checker.value(top.get("input_scale", 10.0), number(0, open_min=True), "input_scale")
    checkpoint_every = checker.value(top.get("checkpoint_every", 10_000), integer(1), "checkpoint_every")
    keep_checkpoints = checker.value(top.get("keep_checkpoints", False), boolean, "keep_checkpoints")
    training_spec = {key: (check, TRAINING_DEFAULTS[key]) for key, check in TRAINING_FIELDS.items()}
    training = checker.fields(checker.mapping(top.get("training"), "training"), training_spec, "training")
    evaluation = checker.fields(checker.mapping(top.get("evaluation"), "evaluation"), EVALUATION_FIELDS, "evaluation")
    resources = checker.fields(checker.mapping(top.get("resources"), "resources"), RESOURCES_FIELDS, "resources")

    methods: dict[str, Method] = {}
    for method_name, raw in checker.mapping(top.get("methods"), "methods").items():
        path = f"methods.{method_name}"
        checker.value(method_name, name_of, path)
        block = dict(checker.mapping(raw, path))
        algo = checker.value(block.pop("algo", None), choice(*ALGOS), f"{path}.algo")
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
        checker.value(task_name, name_of, path)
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
    checker.value(name, name_of, path)
    checker.unknown(block, {"task", "metric", "greater", "than", "seeds", "level", "evaluated_on"}, path)
    for key in ("task", "metric", "greater", "than"):
        if key not in block:
            checker.problems.append(f"{path}: missing required key {key!r}")
    task = checker.value(block["task"], choice(*declared["tasks"]), f"{path}.task") if "task" in block else None
    metric = checker.value(block["metric"], choice(*CRITERIA), f"{path}.metric") if "metric" in block else None
    greater, than = (checker.value(block[key], choice(*declared["methods"]), f"{path}.{key}") if key in block else None
                     for key in ("greater", "than"))  # fmt: skip
    if greater is not None and greater == than:
        checker.problems.append(f"{path}: 'greater' and 'than' must be two different methods, got {greater!r} twice")
    test_seeds = checker.value(block.get("seeds", list(seeds)), integer_list(0), f"{path}.seeds") or []
    if set(test_seeds) - set(seeds) or len(set(test_seeds)) != len(test_seeds):
        checker.problems.append(f"{path}.seeds: must be distinct seeds of the study ({seeds}), got {test_seeds}")
    level = checker.value(block.get("level", 0.05), number(0, 1, open_min=True), f"{path}.level")
    evaluated_on = None
    if "evaluated_on" in block and task in tasks:
        counts = list(tasks[task].transfer_n_objects)
        evaluated_on = checker.value(block["evaluated_on"], integer(1), f"{path}.evaluated_on")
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
               "training", "curve_every", "checkpoint_every", "collision_penalty"}  # fmt: skip
    checker.unknown(block, allowed, path)
    schedule = checker.mapping(block.get("training"), f"{path}.training")
    checker.unknown(schedule, SCHEDULE_FIELDS, f"{path}.training")
    training = {key: checker.value(value, TRAINING_FIELDS[key], f"{path}.training.{key}")
                for key, value in schedule.items() if key in SCHEDULE_FIELDS}  # fmt: skip
    curve_every, checkpoint_every = (checker.value(block[key], integer(1), f"{path}.{key}") if key in block else None
                                     for key in ("curve_every", "checkpoint_every"))  # fmt: skip
    config = checker.value(block.get("config"), choice(*CONFIGS), f"{path}.config")
    reward_type = None
    if "reward_type" in block:
        reward_type = checker.value(block["reward_type"], choice(*REWARD_TYPES), f"{path}.reward_type")
    budget = checker.value(block.get("budget"), integer(1), f"{path}.budget")
    demonstrations = checker.value(block.get("demonstrations", 0), integer(0), f"{path}.demonstrations")
    penalty = checker.value(block.get("collision_penalty", 0.0), number(0), f"{path}.collision_penalty")
    takes_objects = config in OBJECT_COUNT_CONFIGS
    n_objects = None
    if "n_objects" in block:
        n_objects = checker.value(block["n_objects"], integer(1), f"{path}.n_objects")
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
        stage_spec = {"n_objects": (integer(1), None), "steps": (integer(1), None)}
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
    transfer = checker.value(block.get("transfer_n_objects", []), integer_list(1, allow_empty=True),
                             f"{path}.transfer_n_objects") or []  # fmt: skip
    if transfer and not takes_objects:
        checker.problems.append(f"{path}.transfer_n_objects: configuration {config!r} has a fixed number of objects")
    if config is None or budget is None:
        return None
    return Task(name, config, n_objects, budget, tuple(stages), tuple(transfer), reward_type, demonstrations or 0,
                training, curve_every, checkpoint_every, penalty or 0.0)  # fmt: skip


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
