"""Shared fixtures: where the authors' real data lies (../shared/data beside the project)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

import kinodyn  # noqa: F401  (first: pins the numerics before NumPy or torch loads)

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = PROJECT_ROOT.parent / "shared" / "data"
#: The console script ``kinodyn`` (pyproject's [project.scripts]) of the running interpreter's
#: environment; a test runs it as a user would, with PYTHONPATH naming a copy's src/ first.
KINODYN = str(Path(sys.executable).parent / "kinodyn")

#: The test modules that take minutes, in the order they start (``python -m pytest
#: --durations=0``). pytest-xdist hands whole modules to the workers in collection order
#: (pyproject's ``--no-loadscope-reorder``; its default puts the modules with the most tests
#: first, so these few-test, long modules started last and one ran alone at the end), so the
#: long ones start first and the short ones fill in around them. test_experiments comes
#: first: it builds the session's smoke baseline (:func:`smoke_baseline`), while the other
#: worker runs the long modules that need none; the other users of the baseline follow.
LONG_MODULES: tuple[str, ...] = (
    "test_experiments", "test_readme_experiments", "test_own_data", "test_fresh_clone",
    "test_sweep_report", "test_audit_reproduce", "test_features", "test_slurm", "test_online",
    "test_explain_benchmark", "test_crash", "test_pipeline_hashing")


def git(root: Path, *args: str) -> str:
    """Run ``git *args`` in ``root`` as the test author ``t <t@t>`` (no global identity
    needed); return its stdout, stripped, and fail loudly, with git's stderr, on an error."""
    result = subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
                            cwd=root, capture_output=True, text=True)
    assert result.returncode == 0, f"git {' '.join(args)} failed in {root}:\n{result.stderr}"
    return result.stdout.strip()


def commit(root: Path, message: str, *flags: str) -> str:
    """``git add -A`` and ``git commit -qm message *flags`` in ``root``; return the new HEAD."""
    git(root, "add", "-A")
    git(root, "commit", "-qm", message, *flags)
    return git(root, "rev-parse", "HEAD")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The modules of :data:`LONG_MODULES` first, in its order; the others after, as
    collected; each module's own tests keep their order (a stable sort)."""
    rank = {name: index for index, name in enumerate(LONG_MODULES)}
    items.sort(key=lambda item: rank.get(item.path.stem, len(rank)))


@pytest.fixture(scope="session")
def real_data() -> Path:
    """The folder holding cutting_datasets/ and dataset_descriptions.csv."""
    if not (SHARED_DATA / "cutting_datasets").is_dir():
        pytest.skip(f"the authors' data is not at {SHARED_DATA} (see ../shared/data/README.md)")
    return SHARED_DATA


@pytest.fixture()
def one_torch_thread() -> Iterator[None]:
    """One torch thread for the test, as every stage sets; the previous count restored."""
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


@dataclass(frozen=True)
class BuiltProject:
    """A copy of the repository with a pipeline run in it, built once per session
    (:func:`smoke_baseline`, :func:`cutting_data_stages`)."""

    root: Path
    #: what its ``dvc repro`` printed (stdout and stderr)
    repro_log: str


def built_once(tmp_path_factory: pytest.TempPathFactory, name: str,
               build: Callable[[Path], str]) -> tuple[Path, str]:
    """``build(project)`` run once per test session, its project and returned log shared.

    The pytest-xdist workers of one session share it: it lies in their common temporary
    folder (``name``/repo), and the first worker to ask builds it while any other that asks
    waits on a lock (conftest.LONG_MODULES puts the long modules that need none between)."""
    import fcntl

    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent  # the session's folder, above each worker's own
    folder = shared / name
    log_file = folder / "build.log"
    with (shared / f"{name}.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not log_file.is_file():
            if folder.exists():  # a build that failed: start again
                shutil.rmtree(folder)
            folder.mkdir()
            log_file.write_text(build(folder / "repo"))  # written last: the build is whole
    return folder / "repo", log_file.read_text()


@pytest.fixture(scope="session")
def smoke_baseline(tmp_path_factory: pytest.TempPathFactory) -> BuiltProject:
    """A copy of the repository (no raw data) at a committed smoke baseline, built once per
    test session (:func:`built_once`): ``kinodyn config dataset=smoke`` committed ("smoke
    params": the code and params the run is made from), the whole ``dvc repro``, then its
    lock and reports committed ("smoke baseline"). Look at it, run dvc commands that change
    nothing; a test that changes it takes :func:`smoke_copy`."""
    from pipeline_copy import compose, copy_project, dvc

    def build(project: Path) -> str:
        copy_project(project, None)
        compose(project, "dataset=smoke")
        commit(project, "smoke params")
        log = dvc(project, "repro")
        commit(project, "smoke baseline")
        return log

    return BuiltProject(*built_once(tmp_path_factory, "smoke-baseline", build))


@pytest.fixture()
def smoke_copy(smoke_baseline: BuiltProject, tmp_path: Path) -> Path:
    """This test's own copy of :func:`smoke_baseline` (``tmp_path``/repo), its DVC cache
    included: the same commits and outputs, free to change."""
    from pipeline_copy import copy_built

    return copy_built(smoke_baseline.root, tmp_path / "repo")


#: The stages that turn raw trials into images and labels.
DATA_STAGES = frozenset({"ingest", "scale", "encode", "label"})


@pytest.fixture(scope="session")
def cutting_data_stages(tmp_path_factory: pytest.TempPathFactory,
                        real_data: Path) -> BuiltProject:
    """A copy of the repository linked to the authors' cutting data, ``kinodyn config
    dataset=cutting`` composed (not committed), and ``dvc repro`` of :data:`DATA_STAGES` run:
    built once per session (:func:`built_once`). A test copies it before it changes anything
    (pipeline_copy.copy_built)."""
    from pipeline_copy import compose, copy_project, dvc

    def build(project: Path) -> str:
        copy_project(project, real_data)
        compose(project, "dataset=cutting")
        return dvc(project, "repro", *sorted(DATA_STAGES))

    return BuiltProject(*built_once(tmp_path_factory, "cutting-data-stages", build))
