"""The import graph of sb3_dair and bimanual_gym: no cycles, lazy (function-level) imports included, and every
package importing only its own layer or lower ones (docs/architecture.md, "Import layers").

A module that imports another inside a function still depends on it: hiding an import in a function only moves a
loop from import time to call time. The graph is read from the source with :mod:`ast` (nothing is imported), every
``import`` statement counted wherever it is.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sb3_dair", "bimanual_gym")


def module_files() -> dict[str, Path]:
    """Every module of :data:`PACKAGES` by dotted name (a package by its ``__init__``)."""
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    package = module.split(".") if is_package else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join([*base, *([node.module] if node.module else [])])


def imported_modules(module: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``module`` imports anywhere in its source.

    ``from package import name`` counts as importing ``package.name`` when that is a module, else ``package``. The
    parent packages Python initialises on the way are not counted: every submodule would otherwise depend on its
    package's ``__init__``, which re-exports it.
    """
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, module, path.name == "__init__.py")
            found |= {f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names}
    return (found & known) - {module}


def import_graph() -> dict[str, set[str]]:
    modules = module_files()
    known = set(modules)
    return {module: imported_modules(module, path, known) for module, path in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of modules (first repeated last), or ``None`` (depth-first search)."""
    done: set[str] = set()  # every path from these is explored: no cycle through them

    def visit(path: list[str]) -> list[str] | None:
        for target in sorted(graph[path[-1]]):
            if target in path:
                return [*path[path.index(target) :], target]
            if target not in done and (cycle := visit([*path, target])):
                return cycle
        done.add(path[-1])
        return None

    for start in sorted(graph):
        if start not in done and (cycle := visit([start])):
            return cycle
    return None


#: the command-line programs: each uses the layers below, none another
PROGRAMS = ("sb3_dair.cli", "sb3_dair.curriculum", "sb3_dair.generalization", "sb3_dair.study")
#: the layers, lowest first: a module imports from its own layer or lower ones, and the programs (each its own package
#: or module) never import one another; docs/architecture.md draws the same picture
LAYERS = (
    ("bimanual_gym",),
    ("sb3_dair.tools", "sb3_dair.validation"),
    ("sb3_dair.common",),
    ("sb3_dair.dair", "sb3_dair.maddpg", "sb3_dair.mlp"),
    (
        "sb3_dair",
        "sb3_dair.callbacks",
        "sb3_dair.evaluation",
        "sb3_dair.reference_policies",
        "sb3_dair.attention_stats",
        "sb3_dair.plots",
    ),
    ("sb3_dair.zoo",),
    PROGRAMS,
    ("sb3_dair.__main__",),  # python -m sb3_dair: the cli
)


def unit(module: str) -> str:
    """The entry of :data:`LAYERS` a module belongs to (its longest prefix there; the entry ``sb3_dair`` is the
    package's ``__init__`` only, so that a new module must be placed)."""
    names = [
        name
        for layer in LAYERS
        for name in layer
        if module == name or (module.startswith(f"{name}.") and name != "sb3_dair")
    ]
    assert names, f"{module} is in no layer of LAYERS: add it"
    return max(names, key=len)


def layer(module: str) -> int:
    return next(index for index, names in enumerate(LAYERS) if unit(module) in names)


def test_cycle_finder_sees_a_lazy_loop(tmp_path):
    # the test below would pass vacuously if function-level imports were missed
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from pkg.b import f\n")
    (package / "b.py").write_text("def f():\n    from pkg import a\n")
    modules = {"pkg": package / "__init__.py", "pkg.a": package / "a.py", "pkg.b": package / "b.py"}
    graph = {name: imported_modules(name, path, set(modules)) for name, path in modules.items()}
    assert graph == {"pkg": set(), "pkg.a": {"pkg.b"}, "pkg.b": {"pkg.a"}}
    assert find_cycle(graph) == ["pkg.a", "pkg.b", "pkg.a"]


def test_relative_imports_resolve(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("from . import sibling\nfrom ..other import thing\n")
    known = {"pkg.sub.sibling", "pkg.other"}
    assert imported_modules("pkg.sub.m", path, known) == known


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_walked(package):
    assert any(module.startswith(f"{package}.") for module in import_graph())


def test_packages_import_only_their_layer_or_lower():
    wrong = [
        f"{module} -> {target}"
        for module, targets in import_graph().items()
        for target in sorted(targets)
        if layer(target) > layer(module)
        or (unit(module) in PROGRAMS and unit(target) in PROGRAMS and unit(target) != unit(module))
    ]
    assert wrong == []


def test_no_import_cycles():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])
