"""The layers import downward only: the library (``controllers``, ``telecoop_envs``,
``assets``) imports none of its users (``scripted_operators``, ``learned_operators``,
``benchmarks``) nor the application (``telecoop``, the command), so it installs and runs
without them."""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIBRARY = ("controllers", "telecoop_envs", "assets")
ABOVE = {"scripted_operators", "learned_operators", "benchmarks", "telecoop"}


def imported_packages(path: pathlib.Path) -> set[str]:
    """The top-level packages ``path`` imports, at any depth of its code."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", LIBRARY)
def test_the_library_imports_none_of_its_users(package: str) -> None:
    upward = {str(p.relative_to(ROOT)): sorted(imported_packages(p) & ABOVE) for p in (ROOT / package).rglob("*.py")}
    assert {p: names for p, names in upward.items() if names} == {}
