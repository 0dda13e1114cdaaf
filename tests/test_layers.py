"""The layers import downward only, and nothing imports in a circle.

The floors, lowest first (a module may import its own room and the floors below it, never
a room beside or above it):

- the packages: ``assets`` and ``run_tools`` (run infrastructure: parallel backends,
  results files, figures) < ``controllers`` < ``telecoop_envs`` < ``scripted_operators``
  < ``learned_operators`` < ``benchmarks`` < ``telecoop`` (the application);
- inside ``telecoop_envs``: ``core`` (the ground floor) < ``physics`` and ``teleop``
  (which do not import each other) < the base env (``env``, ``threaded_vector_env``, ``goal_conditioned``) <
  ``tasks`` < the package (``__init__``, which registers the ids) < ``env_docs`` (the
  generated docs of the registered envs).

So the library (``controllers``, ``telecoop_envs``, ``assets``) installs and runs without
its users, and a training run's modules read as one straight pipeline.
"""

from __future__ import annotations

import ast
import pathlib
from collections.abc import Iterator

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE_FLOORS = {
    "assets": 0,
    "run_tools": 0,
    "controllers": 1,
    "telecoop_envs": 2,
    "scripted_operators": 3,
    "learned_operators": 4,
    "benchmarks": 5,
    "telecoop": 6,
}
ENV_FLOORS = {
    "core": 0,
    "physics": 1,
    "teleop": 1,
    "env": 2,
    "threaded_vector_env": 2,
    "goal_conditioned": 2,
    "tasks": 3,
    "__init__": 4,
    "env_docs": 5,
}


def _module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for package in PACKAGE_FLOORS for p in (ROOT / package).rglob("*.py")}


def _resolved(name: str) -> str | None:
    """The module of ours that importing ``name`` runs (its longest known prefix)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imported_modules(module: str) -> Iterator[str]:
    """The modules of ours that ``module`` imports, at any depth of its code (imports
    inside functions count: they close a circle as surely when they run)."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                above = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*above, base] if base else above)
            targets = [base + "." + alias.name if (base + "." + alias.name) in MODULES else base for alias in node.names]
        else:
            continue
        for target in targets:
            resolved = _resolved(target)
            if resolved is not None and resolved != module:
                yield resolved


def _room(module: str) -> tuple[str, tuple[int, int]]:
    """The room a module lives in (a package, or a part of ``telecoop_envs``) and its floor:
    the package's, then the part's inside ``telecoop_envs``."""
    package, _, rest = module.partition(".")
    if package != "telecoop_envs":
        return package, (PACKAGE_FLOORS[package], 0)
    part = rest.partition(".")[0] or "__init__"
    return f"telecoop_envs.{part}", (PACKAGE_FLOORS[package], ENV_FLOORS[part])


def test_every_room_of_telecoop_envs_has_a_floor() -> None:
    folder = ROOT / "telecoop_envs"
    parts = {p.stem for p in folder.glob("*.py")} | {p.parent.name for p in folder.glob("*/__init__.py")}
    assert parts == set(ENV_FLOORS)


@pytest.mark.parametrize("package", sorted(PACKAGE_FLOORS))
def test_every_import_goes_down_a_floor_or_stays_in_its_room(package: str) -> None:
    wrong = {}
    for module in sorted(m for m in MODULES if m.split(".")[0] == package):
        room, floor = _room(module)
        upward = sorted({t for t in imported_modules(module) if _room(t)[0] != room and _room(t)[1] >= floor})
        if upward:
            wrong[module] = upward
    assert wrong == {}


def test_no_module_imports_in_a_circle() -> None:
    graph = {module: set(imported_modules(module)) for module in MODULES}
    circles, done, path = [], set(), list[str]()

    def visit(module: str) -> None:
        if module in path:
            circles.append([*path[path.index(module) :], module])
            return
        if module in done:
            return
        path.append(module)
        for target in sorted(graph[module]):
            visit(target)
        path.pop()
        done.add(module)

    for module in sorted(graph):
        visit(module)
    assert circles == []
