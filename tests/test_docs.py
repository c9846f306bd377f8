"""Every command and code block of README.md and docs/*.md runs as written, with a tiny budget.

What is run: fenced blocks. ```` ```bash ```` (``sh``, ``shell``) blocks are shell commands, ```` ```python ```` blocks
Python; ``text``, ``yaml`` and the like are not code, and a fence without a language fails the test (write ``text``
for a usage synopsis). Inline code in the prose is not run, but a ``python -m MODULE`` or ``python SCRIPT.py`` there
must name a module or script that exists.

Markers, an HTML comment on the line right before a fence:

- ``<!-- docs-test: skip (reason) -->``: not run (e.g. a CUDA-only line); the reason is required;
- ``<!-- docs-test: help -->``: every command of the block runs with ``--help`` appended, for runs that cannot be
  made small (e.g. the whole test suite).

How: the shell commands of a document (continuation lines joined, a heredoc kept with its command) run one by one with
``bash -e -o pipefail -c``, in document order, in one scratch folder per document that links ``zoo_configs/`` and
``examples/``, with ``python`` the interpreter running the tests; then the document's Python blocks run together in
one process, in the same folder. The set-up steps of an ``&&`` chain (``python3 -m venv``, activating it,
``pip install``) are not run, the tests run in the installed environment, but the extras that ``pip install
".[EXTRA]"`` names must exist in pyproject.toml. Each command and Python block first goes through :data:`BUDGET`.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL, PYTHON = ("bash", "sh", "shell"), ("python",)
NOT_CODE = ("text", "yaml", "toml", "json", "console-output")
#: folders of the repository that documented commands use by relative path
LINKED = ("zoo_configs", "examples", "studies", "benchmarks")
TINY_STEPS = "200"
#: a tiny copy of a curriculum file: every stage's budget is TINY_STEPS, one evaluation episode
TINY_CURRICULUM_PREFIX = "docs_test_tiny_"

#: commands known to fail today: prefix -> reason; a failure of one of them makes the test xfail, not fail
#: (pytest.xfail with strict=False semantics: the test passes once the command works)
KNOWN_FAILURES: dict[str, str] = {}

ZOO = r"python -m (?:sb3_dair\.zoo |rl_zoo3\.)"
ZOO_RUN = rf"{ZOO}(?:train|enjoy|record_video)\b"

#: budget substitutions: (the shell commands they apply to, or "python" for Python blocks; pattern; replacement; why).
#: A replacement that starts with a space is appended when the pattern is not in the command (a flag whose default is
#: a long run).
BUDGET: list[tuple[str, str, str, str]] = [
    (rf"{ZOO}train\b", r" (?:-n|--n-timesteps) \S+", f" -n {TINY_STEPS}", "training steps (default: the config's)"),
    (rf"{ZOO}enjoy\b", r" (?:-n|--n-timesteps) \S+", " -n 60", "steps replayed"),
    (rf"{ZOO}record_video\b", r" (?:-n|--n-timesteps) \S+", " -n 10", "video frames"),
    (ZOO_RUN, r"--n-trials \d+", "--n-trials 2", "Optuna trials per worker"),
    (ZOO_RUN, r"--n-evaluations \d+", "--n-evaluations 1", "evaluations per Optuna trial"),
    (ZOO_RUN, r"--eval-episodes \d+", "--eval-episodes 1", "episodes per evaluation"),
    (ZOO_RUN, r"--eval-freq [1-9]\d*", "--eval-freq 100", "evaluate within the tiny run"),
    (ZOO_RUN, r"--save-freq [1-9]\d*", "--save-freq 100", "checkpoint within the tiny run"),
    (rf"{ZOO}enjoy\b", r" --no-render", " --no-render", "no display in the tests"),
    (r"python examples/train_dair\.py", r" --total-timesteps \S+", f" --total-timesteps {TINY_STEPS}", "steps"),
    (r"python examples/train_dair\.py", r" --eval-episodes \S+", " --eval-episodes 1", "evaluation episodes"),
    (r"python examples/train_dair\.py", r" --num-threads \S+", " --num-threads 1", "one torch thread per test process"),
    (
        r"python -m sb3_dair\.curriculum",
        r"--curriculum (?:\S+/)?(\S+\.yml)",
        rf"--curriculum {TINY_CURRICULUM_PREFIX}\1",
        "the curriculum file with every stage budget at TINY_STEPS (written by the test)",
    ),
    (r"python -m sb3_dair\.curriculum", r"--save-freq [1-9]\d*", "--save-freq 100", "checkpoint within the run"),
    (r"python -m sb3_dair(?: evaluate|\.generalization)", r"--episodes \d+", "--episodes 1", "evaluation episodes"),
    (r"cat > \S+\.yml <<", r"\bepisodes: \d+", "episodes: 1", "evaluation episodes of a manifest written inline"),
    ("python", r"\.learn\(\s*[\d_]+", f".learn({TINY_STEPS}", "model.learn budgets"),
    ("python", r"\beval_freq=[\d_]+", "eval_freq=25", "evaluate within the tiny run (25 calls of 4 envs)"),
    ("python", r"\bn_eval_episodes=\d+", "n_eval_episodes=1", "episodes per evaluation"),
]
SETUP_STEP = re.compile(r"^(?:python3? -m venv\b|\. \S*activate$|source \S*activate$|pip install\b)")
PIP_EXTRAS = re.compile(r"pip install (?:-e )?[\"']?\.\[([\w,-]+)\]")
FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[^\n`]*)\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.M | re.S)
MARKER = re.compile(r"^\s*<!--\s*docs-test:\s*(?P<action>\w+)\s*(?P<reason>.*?)\s*-->\s*$")
INLINE_COMMAND = re.compile(r"`python (?:-m (?P<module>[\w.]+)|(?P<script>[\w./-]+\.py))[^`]*`")


@dataclass
class Block:
    document: Path
    line: int
    lang: str
    body: str
    action: str = "run"  # run, skip or help

    @property
    def where(self) -> str:
        return f"{self.document.relative_to(ROOT)}:{self.line}"


@dataclass
class Document:
    path: Path
    blocks: list[Block] = field(default_factory=list)

    def code(self, kinds: tuple[str, ...]) -> list[Block]:
        return [block for block in self.blocks if block.lang in kinds and block.action != "skip"]


def read_document(path: Path) -> Document:
    text = path.read_text()
    document = Document(path)
    for match in FENCE.finditer(text):
        line = text.count("\n", 0, match.start()) + 1
        before = text[: match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = MARKER.match(before)
        block = Block(path, line, match["lang"].strip(), _dedent(match["body"], match["indent"]))
        if marker:
            block.action = marker["action"]
            if block.action not in ("skip", "help"):
                raise ValueError(f"{block.where}: unknown docs-test marker {block.action!r}: use skip or help")
            if block.action == "skip" and not marker["reason"].strip("() "):
                raise ValueError(f"{block.where}: docs-test: skip needs a reason, e.g. skip (needs CUDA)")
        document.blocks.append(block)
    return document


def _dedent(body: str, indent: str) -> str:
    return "\n".join(line.removeprefix(indent) for line in body.splitlines())


def shell_commands(body: str) -> list[str]:
    """Logical commands of a shell block: continuation lines joined, a heredoc's lines kept with its command,
    comment and blank lines dropped."""
    lines, commands, k = body.splitlines(), [], 0
    while k < len(lines):
        command, k = lines[k].strip(), k + 1
        if not command or command.startswith("#"):
            continue
        while command.endswith("\\"):
            command, k = command[:-1].rstrip() + " " + lines[k].strip(), k + 1
        if heredoc := re.search(r"<<-?\s*['\"]?(\w+)['\"]?", command):
            end = lines.index(heredoc[1], k)
            command, k = "\n".join([command, *lines[k : end + 1]]), end + 1
        commands.append(command)
    return commands


def apply_budget(code: str, python: bool = False) -> str:
    """A shell command or (``python``) a Python block with the :data:`BUDGET` substitutions that apply to it."""
    for applies_to, pattern, replacement, _ in BUDGET:
        if (applies_to == "python") != python or (not python and not re.match(applies_to, code)):
            continue
        if re.search(pattern, code):
            code = re.sub(pattern, replacement, code)
        elif replacement.startswith(" "):
            code = _append(code, replacement)
    return code


def _append(command: str, flag: str) -> str:
    first, sep, rest = command.partition("\n")  # a heredoc's document stays below the command line
    head, hash_, comment = first.partition("  #")
    return head.rstrip() + flag + (f"  {hash_.strip()}{comment}" if hash_ else "") + sep + rest


def extras() -> set[str]:
    """The extras of pyproject.toml (read without tomllib, which Python 3.10 lacks)."""
    text = (ROOT / "pyproject.toml").read_text()
    section = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    return set(re.findall(r"^([\w-]+)\s*=", section, re.M))


def runnable(command: str, action: str) -> list[str]:
    """The steps of an ``&&`` chain that the test runs: set-up steps dropped (their extras checked), budget applied,
    ``--help`` appended for a ``help`` block."""
    steps = []
    for step in (part.strip() for part in command.split(" && ")):
        for names in PIP_EXTRAS.findall(step):
            missing = set(names.split(",")) - extras()
            assert not missing, f"{step!r} names extras {sorted(missing)} that pyproject.toml does not define"
        if SETUP_STEP.match(step):
            continue
        step = apply_budget(step)
        steps.append(_append(step, " --help") if action == "help" else step)
    return steps


def scratch(tmp_path: Path) -> dict[str, str]:
    for name in LINKED:
        (tmp_path / name).symlink_to(ROOT / name)
    for path in (ROOT / "zoo_configs").glob("curriculum*.yml"):
        content = yaml.safe_load(path.read_text())
        for entry in content.values():
            entry["eval_episodes"] = 1
            for stage in entry["stages"]:
                stage["n_timesteps"] = int(TINY_STEPS)
        (tmp_path / f"{TINY_CURRICULUM_PREFIX}{path.name}").write_text(yaml.safe_dump(content))
    python_dir = str(Path(sys.executable).parent)
    return {
        **os.environ,
        "PATH": f"{python_dir}{os.pathsep}{os.environ.get('PATH', '')}",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
        "MUJOCO_GL": "egl",
        "MPLBACKEND": "Agg",
        "OMP_NUM_THREADS": "1",
    }


def run(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def failure(result: subprocess.CompletedProcess, what: str) -> str:
    return f"{what} exited {result.returncode}\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"


DOCUMENT_IDS = [str(path.relative_to(ROOT)) for path in DOCUMENTS]


@pytest.mark.parametrize("path", DOCUMENTS, ids=DOCUMENT_IDS)
def test_fences_have_a_language_and_known_markers(path):
    for block in read_document(path).blocks:
        assert block.lang, f"{block.where}: a fence without a language (bash, python, text, ...)"
        assert block.lang in SHELL + PYTHON + NOT_CODE, f"{block.where}: unknown fence language {block.lang!r}"


@pytest.mark.parametrize("path", DOCUMENTS, ids=DOCUMENT_IDS)
def test_inline_commands_name_existing_modules(path):
    import importlib.util

    for match in INLINE_COMMAND.finditer(path.read_text()):
        if match["module"]:
            assert importlib.util.find_spec(match["module"]) is not None, f"{path.name}: {match[0]}: no such module"
        else:
            assert (ROOT / match["script"]).is_file(), f"{path.name}: {match[0]}: no such script"


@pytest.mark.parametrize("path", DOCUMENTS, ids=DOCUMENT_IDS)
def test_document_runs_as_written(path, tmp_path):
    document = read_document(path)
    shell, python = document.code(SHELL), document.code(PYTHON)
    if not shell and not python:
        pytest.skip("no code")
    env = scratch(tmp_path)
    known = []
    for block in shell:
        for command in shell_commands(block.body):
            for step in runnable(command, block.action):
                result = run(["bash", "-e", "-o", "pipefail", "-c", step], tmp_path, env)
                reason = next((why for prefix, why in KNOWN_FAILURES.items() if step.startswith(prefix)), None)
                if result.returncode != 0 and reason:
                    known.append(f"{block.where}: {reason}")
                    continue
                assert result.returncode == 0, failure(result, f"{block.where}: {step!r}")
    if python:
        script = "\n\n".join(f"# {block.where}\n{apply_budget(block.body, python=True)}" for block in python)
        (tmp_path / "docs_test_blocks.py").write_text(script)  # tracebacks name its lines, each block says where from
        result = run([sys.executable, "docs_test_blocks.py"], tmp_path, env)
        assert result.returncode == 0, failure(result, f"the Python blocks of {path.name}")
    CHECKS.get(path.name, lambda _: None)(tmp_path)
    if known:
        pytest.xfail("; ".join(known))


def check_zoo_recipe(folder: Path) -> None:
    """What docs/zoo.md promises beyond exit codes: is_success in the monitor files, one study from two workers."""
    import optuna

    for run_dir in ("logs/dair/BimanualPointRearrange-v0_1", "logs/tqc/BimanualPointRearrange-v0_1"):
        header = (folder / run_dir / "0.monitor.csv").read_text().splitlines()[1]
        assert header.split(",") == ["r", "l", "t", "is_success"], f"{run_dir}: {header}"
    study = optuna.load_study(study_name="tqc_point", storage=f"sqlite:///{folder / 'tqc_point.db'}")
    assert len(study.trials) == 4  # 2 trials from each worker
    assert (folder / "results" / "point_rearrange.md").is_file()


CHECKS: dict[str, Callable[[Path], None]] = {"zoo.md": check_zoo_recipe}


def test_budget_substitutions():
    assert apply_budget("python -m sb3_dair.zoo train --algo dair -f logs  # note") == (
        f"python -m sb3_dair.zoo train --algo dair -f logs -n {TINY_STEPS}  # note"
    )
    assert apply_budget("python -m rl_zoo3.train -n 30000 --n-trials 10 --eval-episodes 10") == (
        f"python -m rl_zoo3.train -n {TINY_STEPS} --n-trials 2 --eval-episodes 1"
    )
    assert "--curriculum docs_test_tiny_curriculum_cpu.yml" in apply_budget(
        "python -m sb3_dair.curriculum --curriculum zoo_configs/curriculum_cpu.yml"
    )
    learn = "model.learn(120_000, progress_bar=True)"
    assert apply_budget(learn, python=True) == f"model.learn({TINY_STEPS}, progress_bar=True)"
    assert apply_budget(learn) == learn and apply_budget("python -m pytest -n 2") == "python -m pytest -n 2"
    chain = 'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[dev]" && python examples/train_dair.py'
    assert runnable(chain, "run") == [
        f"python examples/train_dair.py --total-timesteps {TINY_STEPS} --eval-episodes 1 --num-threads 1"
    ]
    with pytest.raises(AssertionError, match="nosuch"):
        runnable('pip install -e ".[nosuch]" && python -V', "run")
    heredoc = shell_commands("cat > a.yml <<'EOF'\nepisodes: 50\nEOF\npython -m x \\\n    --y 1\n")
    assert heredoc == ["cat > a.yml <<'EOF'\nepisodes: 50\nEOF", "python -m x --y 1"]
    assert apply_budget(heredoc[0]) == "cat > a.yml <<'EOF'\nepisodes: 1\nEOF"
