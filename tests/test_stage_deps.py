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


def module_file(name: str) -> Path | None:
    """The file of ``kinodyn.<a>.<b>``: ``<a>/<b>.py``, or ``<a>/<b>/__init__.py`` for a package."""
    parts = name.split(".")[1:]
    for candidate in (PACKAGE.joinpath(*parts).with_suffix(".py") if parts else None,
                      PACKAGE.joinpath(*parts, "__init__.py")):
        if candidate is not None and candidate.is_file():
            return candidate
    return None


def kinodyn_imports(path: Path) -> set[str]:
    """Names ``kinodyn.<module>`` imported by the file at ``path`` (one level, not transitive),
    with every package above each (Python runs its ``__init__`` first: ``kinodyn/__init__``
    pins the numerics; its notebook loader is loaded on first use)."""
    names: set[str] = set()
    tree = ast.parse(path.read_text(), filename=str(path))
    # kinodyn/__init__'s own imports are its top-level ones (the loader's run on first use)
    nodes = tree.body if path == PACKAGE / "__init__.py" else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "kinodyn" or node.module.startswith("kinodyn."):
                if node.module != "kinodyn":
                    names.add(node.module)
                names.update(f"{node.module}.{alias.name}" for alias in node.names
                             if module_file(f"{node.module}.{alias.name}") is not None)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names if alias.name.startswith("kinodyn."))
    for name in list(names):
        parts = name.split(".")
        names.update(".".join(parts[:i]) for i in range(1, len(parts)))
    return names


def module_closure(path: Path) -> set[str]:
    """Repository paths of the kinodyn modules ``path`` runs, transitively."""
    seen: set[str] = set()
    pending = [path]
    while pending:
        for name in kinodyn_imports(pending.pop()):
            module = module_file(name)
            assert module is not None, f"{path}: no file for {name}"
            relative = module.relative_to(PROJECT_ROOT).as_posix()
            if relative not in seen:
                seen.add(relative)
                pending.append(module)
    return seen


def test_closure_follows_imports_transitively(tmp_path: Path) -> None:
    assert "src/kinodyn/pipeline/artifacts.py" in module_closure(
        PACKAGE / "learn" / "experiment.py")
    assert module_closure(PACKAGE / "errors.py") == set()


@pytest.mark.parametrize("name", sorted(STAGES))
def test_stage_declares_the_modules_it_imports(name: str) -> None:
    stage = STAGES[name]
    module = f"stages/{name}.py"
    assert stage["cmd"].startswith(f"python -m stages.{name} ")
    deps = set(stage["deps"])
    # Python runs stages/__init__ (which pins the numerics) before the stage's module
    needed = {module, "stages/__init__.py"} | module_closure(PROJECT_ROOT / module) \
        | module_closure(PROJECT_ROOT / "stages" / "__init__.py")
    assert sorted(needed - deps) == []
