"""A throwaway copy of this repository, run with the real `dvc` (for the slow tests)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml
from conftest import KINODYN, PROJECT_ROOT


def copy_project(destination: Path, data: Path | None) -> Path:
    """Copy the files git tracks (as the working tree has them) and link the raw data.

    Untracked files are left out, as a fresh clone lacks them: a module that was never
    committed fails here as it would in CI. ``data`` is the folder holding cutting_datasets/
    and dataset_descriptions.csv; ``None`` copies the project as a fresh clone has it, with no
    raw data at all.
    """
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "-z"],
        cwd=PROJECT_ROOT, check=True, capture_output=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        source = PROJECT_ROOT / name
        if source.is_file():
            target = destination / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    (destination / "data" / "raw").mkdir(parents=True, exist_ok=True)
    for name in ("cutting_datasets", "dataset_descriptions.csv") if data else ():
        link = destination / "data" / "raw" / name
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(data / name)  # type: ignore[operator]
    for command in (["git", "init", "-q"], ["git", "add", "-A"],
                    ["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "copy"]):
        subprocess.run(command, cwd=destination, check=True, capture_output=True)
    return destination


def copy_built(source: Path, destination: Path) -> Path:
    """A copy of a built project, to change: its git history, params, dvc.lock, outputs and
    DVC cache, so ``source`` is left as it was and nothing is recomputed.

    The cache is ``.dvc/cache`` inside the project (.dvc/config names no other), so the copy's
    outputs are backed by the copy's own cache. ``.dvc/tmp`` (DVC's state database, keyed to
    the source's inodes, its locks and its experiment queue) is left out: DVC makes it anew.
    The raw-data links stay links.
    """
    dvc_folder = source / ".dvc"

    def ignored(folder: str, names: list[str]) -> list[str]:
        return ["tmp"] if Path(folder) == dvc_folder else []

    shutil.copytree(source, destination, symlinks=True, ignore=ignored)
    return destination


def dvc_executable() -> str:
    """The ``dvc`` of the running environment (beside ``sys.executable``), else PATH's."""
    beside = Path(sys.executable).with_name("dvc")
    return str(beside) if beside.is_file() else "dvc"


def dvc(project: Path, *args: str) -> str:
    """Run ``dvc`` in ``project``; return its combined output, failing loudly on error."""
    result = subprocess.run([dvc_executable(), *args], cwd=project, capture_output=True,
                            text=True)
    output = result.stdout + result.stderr
    assert result.returncode == 0, f"dvc {' '.join(args)} failed:\n{output}"
    return output


def ran_stages(repro_output: str) -> set[str]:
    """Stage names that a ``dvc repro`` log says it ran."""
    return set(re.findall(r"Running stage '([^']+)'", repro_output))


def set_param(project: Path, dotted: str, value: object) -> None:
    path = project / "params.yaml"
    params = yaml.safe_load(path.read_text())
    node = params
    *parents, leaf = dotted.split(".")
    for key in parents:
        node = node[key]
    node[leaf] = value
    path.write_text(yaml.safe_dump(params, sort_keys=False))


def compose(project: Path, *overrides: str) -> None:
    """Rewrite the copy's params.yaml as the composition of its conf/ with ``overrides``."""
    subprocess.run([KINODYN, "config", *overrides], cwd=project,
                   check=True, capture_output=True)
