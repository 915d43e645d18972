"""Every stage declares as DVC deps the code it runs: its module and each kinodyn module it
imports, directly or through another kinodyn module (so a change to any of them reruns it)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import yaml
from conftest import PROJECT_ROOT

PACKAGE = PROJECT_ROOT / "src" / "kinodyn"
STAGES = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]


def kinodyn_imports(path: Path) -> set[str]:
    """Names ``kinodyn.<module>`` imported by the file at ``path`` (one level, not transitive)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "kinodyn":
                names.update(f"kinodyn.{alias.name}" for alias in node.names
                             if (PACKAGE / f"{alias.name}.py").exists())
            elif node.module.startswith("kinodyn."):
                names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names if alias.name.startswith("kinodyn."))
    return names


def module_closure(path: Path) -> set[str]:
    """Repository paths of the kinodyn modules ``path`` runs, transitively."""
    seen: set[str] = set()
    pending = [path]
    while pending:
        for name in kinodyn_imports(pending.pop()):
            module = PACKAGE / f"{name.removeprefix('kinodyn.')}.py"
            relative = module.relative_to(PROJECT_ROOT).as_posix()
            if relative not in seen:
                seen.add(relative)
                pending.append(module)
    return seen


def test_closure_follows_imports_transitively(tmp_path: Path) -> None:
    assert "src/kinodyn/artifacts.py" in module_closure(PACKAGE / "training.py")
    assert module_closure(PACKAGE / "errors.py") == set()


@pytest.mark.parametrize("name", sorted(STAGES))
def test_stage_declares_the_modules_it_imports(name: str) -> None:
    stage = STAGES[name]
    module = f"stages/{name}.py"
    assert stage["cmd"].startswith(f"python -m stages.{name} ")
    deps = set(stage["deps"])
    needed = {module} | module_closure(PROJECT_ROOT / module)
    # __init__ re-exports the notebook loader; the stages never go through it
    needed.discard("src/kinodyn/__init__.py")
    assert sorted(needed - deps) == []
