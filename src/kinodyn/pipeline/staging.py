"""A folder's outputs replaced as a whole or not at all (the aggregate stage's report folder).

The report folder is not one DVC output but several (``report.md``, ``figures/``,
``metrics.json``, ...) beside the train stage's curves, so DVC neither removes a killed run's
leftovers nor can it replace the folder at once. :func:`staged_folder` writes every output into
a staging folder beside it, ``.<name>.<stage>-<pid>.partial``, and only when all are written
moves them in: the record (``provenance.json``, with the SHA-256 of every file of the folder)
is removed first and written last, so a folder either has the record of exactly its files or
has none (``kinodyn audit`` says which). A failure removes the staging folder and leaves the
folder as it was; a kill leaves the staging folder, which the next run of the stage removes
before it starts (and ``.gitignore`` keeps out of git meanwhile).
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from kinodyn.errors import ConfigError
from kinodyn.pipeline.artifacts import write_json
from kinodyn.pipeline.digests import file_sha256, tree_digests

logger = logging.getLogger(__name__)

PARTIAL_SUFFIX = ".partial"
#: The key of the record that lists the folder's files with their SHA-256.
FILES_KEY = "files"


def folder_sha256s(folder: Path, record: str) -> dict[str, str]:
    """``{relative path: SHA-256}`` of every file below ``folder`` but the record itself."""
    return {name: digest for name, digest in tree_digests(folder, file_sha256).items()
            if name != record}


def debris(folder: Path) -> list[Path]:
    """What interrupted runs left: staging folders beside ``folder`` and temporary files (of
    :func:`kinodyn.pipeline.artifacts.atomic_path`) inside it."""
    staged = sorted(folder.parent.glob(f".{folder.name}.*{PARTIAL_SUFFIX}"))
    temporary = sorted(path for path in folder.rglob(".*.tmp")) if folder.is_dir() else []
    return staged + temporary


def remove_debris(folder: Path) -> None:
    for path in debris(folder):
        logger.warning("removing %s, left by an interrupted run", path)
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()


@dataclass
class StagedFolder:
    """The staging folder (:attr:`path`, laid out as the target) and the record to write last.
    """

    target: Path
    path: Path
    record_name: str | None = None
    record: dict[str, Any] = field(default_factory=dict)

    def inside(self, output: Path) -> Path:
        """Where ``output`` (a path inside the target folder) is written while staged."""
        try:
            relative = output.relative_to(self.target)
        except ValueError:
            raise ConfigError(f"{output} is not inside {self.target}: the stage's outputs "
                              f"must all be in its report folder") from None
        return self.path / relative

    def set_record(self, output: Path, record: dict[str, Any]) -> None:
        """Write ``record`` as ``output`` (in the target folder) after every other file, with
        the SHA-256 of the folder's files under :data:`FILES_KEY`."""
        self.record_name = output.relative_to(self.target).as_posix()
        self.record = record

    def commit(self) -> None:
        if self.record_name is None:
            raise ConfigError(f"{self.target}: a staged folder needs its record")
        self.target.mkdir(parents=True, exist_ok=True)
        (self.target / self.record_name).unlink(missing_ok=True)
        replaced = self.path / f".replaced{PARTIAL_SUFFIX}"
        replaced.mkdir()
        for entry in sorted(self.path.iterdir()):
            if entry == replaced:
                continue
            destination = self.target / entry.name
            if destination.exists():
                os.replace(destination, replaced / entry.name)
            os.replace(entry, destination)
        write_json(self.target / self.record_name,
                   {**self.record, FILES_KEY: folder_sha256s(self.target, self.record_name)})


@contextlib.contextmanager
def staged_folder(target: Path, stage: str) -> Iterator[StagedFolder]:
    """Stage the outputs of ``stage`` for the folder ``target``; move them in on success (the
    record last), remove them on failure. Debris of an interrupted earlier run goes first."""
    remove_debris(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = target.parent / f".{target.name}.{stage}-{os.getpid()}{PARTIAL_SUFFIX}"
    staging.mkdir()
    staged = StagedFolder(target, staging)
    try:
        yield staged
        staged.commit()
    finally:
        shutil.rmtree(staging, ignore_errors=True)
