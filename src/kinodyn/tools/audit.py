"""Audit a report folder: does its record still lead back to the run that made it?

``kinodyn audit reports/<dataset> [--reproduce]`` reads the folder's
``provenance.json`` (written by the aggregate stage: the git revision, the Hydra overrides, the
full composed params, the upstream stages' ``dvc.lock`` entries and the MD5 of every raw input
file, and the SHA-256 of every file of the folder) and checks, in order:

0. the record has the shape the aggregate stage writes, and every file of the folder is the
   one the run wrote (none changed, missing or added: a changed digit of an F1 fails here);
1. the recorded params hash to the recorded ``params_sha256``;
2. the revision is a commit of this repository;
3. the recorded overrides, composed with ``conf/`` *as it was at that revision*, give the same
   params hash (skipped, and said, when the params were composed by ``dvc exp run``);
4. every code and config file the stages depended on has, at that revision, the MD5 the run
   recorded (a run made with uncommitted code fails here);
5. every raw input file on disk has the MD5 the run recorded (inputs not on disk are said and
   skipped: simulated data is rebuilt by its stage).

``--reproduce`` then rebuilds the folder in a throwaway ``git worktree`` at that revision, with
the recorded params and the revision's own code (the DVC cache and run-cache shared, so
unchanged stages are restored rather than rerun), and compares every file of the rebuilt folder
with the audited one byte for byte (``provenance.json`` without its ``git`` and ``numerics``
entries, which name the worktree's state and this machine). That holds when this machine
computes like the one that made the run (the two ``numerics`` records match,
:func:`kinodyn.numerics.record.numerics_differences`); when it does not, one line says which
numerics differ, and the folders must hold the same files with the seed-mean F1 scores of
``metrics.json`` equal within ``diff.numerics_tolerance``.

Exit 0 when everything holds, 1 with one line naming what differs, 2 for unusable arguments.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import shutil
import subprocess
import tarfile
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kinodyn.config import compose_params, dvc_executable
from kinodyn.errors import KinodynError
from kinodyn.failures import ArgumentParser
from kinodyn.numerics.record import ACROSS_NUMERICS, metrics_beyond, numerics_differences
from kinodyn.pipeline.provenance import params_digest, tree_md5s
from kinodyn.pipeline.staging import FILES_KEY, debris, folder_sha256s

logger = logging.getLogger("kinodyn.audit")

PROVENANCE_FILE = "provenance.json"


class AuditError(KinodynError):
    """A report whose record does not lead back to its run: one line per difference."""

    def __init__(self, *differences: str) -> None:
        self.differences = differences
        super().__init__("\n".join(differences))


@dataclass(frozen=True)
class RunRecord:
    """What a report folder's ``provenance.json`` says about the run that made it."""

    folder: Path
    revision: str
    dirty: bool | None
    overrides: list[str] | None
    params_yaml: str
    params_sha256: str
    inputs: dict[str, dict[str, str]]
    raw_files: dict[str, dict[str, str]]
    files: dict[str, str]

    @property
    def params(self) -> dict[str, Any]:
        """The composed params the run read (its params.yaml)."""
        return yaml.safe_load(self.params_yaml)


def _is_table(value: object, depth: int) -> bool:
    """Whether ``value`` is ``{str: str}`` (depth 1) or ``{str: {str: str}}`` (depth 2)."""
    if not isinstance(value, dict) or not all(isinstance(key, str) for key in value):
        return False
    if depth == 1:
        return all(isinstance(item, str) for item in value.values())
    return all(_is_table(item, depth - 1) for item in value.values())


#: The record's entries an audit reads, each with what it must be.
_SHAPE: dict[str, tuple[str, Any]] = {
    "git": ("an object with a revision (a run made outside git has none)",
            lambda v: isinstance(v, dict) and isinstance(v.get("revision"), str)
            and bool(v["revision"]) and v.get("dirty") in (True, False, None)),
    "overrides": ("a list of strings or null", lambda v: v is None or (
        isinstance(v, list) and all(isinstance(item, str) for item in v))),
    "params_yaml": ("a string", lambda v: isinstance(v, str)),
    "params_sha256": ("a SHA-256 in hex", lambda v: isinstance(v, str) and len(v) == 64
                      and all(c in "0123456789abcdef" for c in v)),
    "inputs": ("{stage: {path: md5}}", lambda v: _is_table(v, 2)),
    "raw_files": ("{input: {file: md5}}", lambda v: _is_table(v, 2)),
    FILES_KEY: ("{file: sha256}", lambda v: _is_table(v, 1)),
}


def read_record(folder: Path) -> RunRecord:
    """Parse ``folder/provenance.json`` and check its shape; a record that is not UTF-8 JSON,
    lacks an entry or holds one of the wrong type is refused, one line per entry."""
    path = folder / PROVENANCE_FILE
    if not path.is_file():
        partial = [p.name for p in debris(folder)]
        raise AuditError(f"{path}: no provenance record " + (
            f"(an interrupted run left {', '.join(partial)}: run dvc repro)" if partial
            else "(the aggregate stage writes it; a folder without one was not finished)"))
    try:
        record = json.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as error:
        raise AuditError(f"{path}: not UTF-8 (byte {error.start})") from None
    except json.JSONDecodeError as error:
        raise AuditError(f"{path}: not a JSON file ({error})") from None
    if not isinstance(record, dict):
        raise AuditError(f"{path}: the record is not a JSON object")
    missing = [key for key in _SHAPE if key not in record]
    if missing:
        raise AuditError(f"{path}: the record has no {', '.join(missing)} (made before reports "
                         f"recorded {'their files' if missing == [FILES_KEY] else 'their runs'}"
                         f"; rebuild it with dvc repro)")
    wrong = [f"{path}: {key} is not {what}" for key, (what, fits) in _SHAPE.items()
             if not fits(record[key])]
    if wrong:
        raise AuditError(*wrong)
    return RunRecord(folder=folder, revision=record["git"]["revision"],
                     dirty=record["git"].get("dirty"), overrides=record["overrides"],
                     params_yaml=record["params_yaml"], params_sha256=record["params_sha256"],
                     inputs=record["inputs"], raw_files=record["raw_files"],
                     files=record[FILES_KEY])


def check_files(record: RunRecord) -> list[str]:
    """Step 0: every file of the folder is the one the run wrote (its SHA-256), none missing,
    none added; one line per difference."""
    on_disk = folder_sha256s(record.folder, PROVENANCE_FILE)
    differences = []
    for name in sorted(set(record.files) | set(on_disk)):
        shown = record.folder / name
        if name not in on_disk:
            differences.append(f"{shown}: missing (the run wrote it)")
        elif name not in record.files:
            differences.append(f"{shown}: not written by the run")
        elif on_disk[name] != record.files[name]:
            differences.append(f"{shown}: changed since the run wrote it (sha256 "
                               f"{on_disk[name][:12]}…, the run wrote {record.files[name][:12]}…)")
    if differences:
        raise AuditError(*differences)
    return [f"{len(on_disk)} files as the run wrote them"]


def git(root: Path, *args: str, binary: bool = False) -> Any:
    result = subprocess.run(["git", *args], cwd=root, capture_output=True, text=not binary)
    if result.returncode != 0:
        raise AuditError(f"git {' '.join(args)}: "
                         f"{(result.stderr if not binary else result.stderr.decode()).strip()}")
    return result.stdout


def repository_root(folder: Path) -> Path:
    return Path(git(folder, "rev-parse", "--show-toplevel").strip())


def conf_at(root: Path, revision: str, destination: Path) -> Path:
    """Extract ``conf/`` as it was at ``revision`` into ``destination``; return its path."""
    archive = destination / "conf.tar"
    archive.write_bytes(git(root, "archive", "--format=tar", revision, "conf", binary=True))
    with tarfile.open(archive) as tar:
        tar.extractall(destination, filter="data")
    return destination / "conf"


def check_params(record: RunRecord, root: Path) -> list[str]:
    """Steps 1-3: the params, their hash, the revision and the overrides' composition."""
    notes = []
    if params_digest(record.params) != record.params_sha256:
        raise AuditError(f"{record.folder / PROVENANCE_FILE}: the recorded params hash to "
                         f"{params_digest(record.params)[:16]}…, not the recorded "
                         f"{record.params_sha256[:16]}…")
    try:
        git(root, "cat-file", "-e", f"{record.revision}^{{commit}}")
    except AuditError:
        raise AuditError(f"revision {record.revision[:12]} is not a commit of {root} (fetch it, "
                         f"or the history was rewritten)") from None
    if record.overrides is None:
        notes.append("overrides not recorded (params composed by dvc exp run): the recorded "
                     "params are checked by their hash only")
        return notes
    with tempfile.TemporaryDirectory(prefix="kinodyn-audit-") as scratch:
        composed = compose_params(conf_at(root, record.revision, Path(scratch)),
                                  record.overrides)
    digest = params_digest(composed)
    if digest != record.params_sha256:
        raise AuditError(f"overrides [{' '.join(record.overrides)}] compose, with conf/ at "
                         f"{record.revision[:12]}, to params {digest[:16]}…, not the run's "
                         f"{record.params_sha256[:16]}…")
    composed["overrides"] = record.overrides
    if yaml.safe_dump(composed, sort_keys=False) != yaml.safe_dump(record.params,
                                                                   sort_keys=False):
        raise AuditError(f"overrides [{' '.join(record.overrides)}] compose, with conf/ at "
                         f"{record.revision[:12]}, to the run's values in another order (the "
                         f"order of models decides the report's rows)")
    notes.append(f"overrides [{' '.join(record.overrides)}] compose at {record.revision[:12]} "
                 f"to the recorded params {digest[:16]}…")
    return notes


def check_code(record: RunRecord, root: Path) -> list[str]:
    """Step 4: each file dependency tracked at the revision has the MD5 the run recorded."""
    tracked = set(git(root, "ls-tree", "-r", "--name-only", record.revision).splitlines())
    checked = 0
    for stage, files in sorted(record.inputs.items()):
        for key, md5 in sorted(files.items()):
            kind, path = key.split(":", 1)
            if kind != "deps" or path not in tracked:
                continue
            blob = git(root, "show", f"{record.revision}:{path}", binary=True)
            actual = hashlib.md5(blob).hexdigest()  # noqa: S324 - DVC's content hash
            if actual != md5:
                raise AuditError(
                    f"{path} (stage {stage}): md5 {actual} at {record.revision[:12]}, the run "
                    f"used {md5}" + (" (the run was made with uncommitted code)"
                                     if record.dirty else ""))
            checked += 1
    return [f"{checked} code and config dependencies match {record.revision[:12]}"]


def check_data(record: RunRecord, root: Path) -> list[str]:
    """Step 5: the raw input files on disk have the MD5s the run recorded."""
    notes = []
    for name, recorded in sorted(record.raw_files.items()):
        on_disk = root / name
        if not on_disk.exists():
            notes.append(f"{name}: not on disk, not checked")
            continue
        actual = tree_md5s(on_disk)
        for relative, md5 in sorted(recorded.items()):
            shown = f"{name}/{relative}" if relative else name
            if relative not in actual:
                raise AuditError(f"{shown}: missing on disk (the run read it, md5 {md5})")
            if actual[relative] != md5:
                raise AuditError(f"{shown}: md5 {actual[relative]} on disk, the run read {md5}")
        extra = sorted(set(actual) - set(recorded))
        if extra:
            raise AuditError(f"{name}/{extra[0]}: on disk but not read by the run")
        notes.append(f"{name}: {len(recorded)} file{'s' if len(recorded) != 1 else ''} "
                     f"as the run read {'them' if len(recorded) != 1 else 'it'}")
    return notes


def audit(folder: Path) -> list[str]:
    """Steps 1-5; returns what was checked, raises :class:`AuditError` on the first difference."""
    record = read_record(folder)
    root = repository_root(folder)
    notes = [f"{folder}: made at {record.revision[:12]}"
             + (" (with uncommitted changes)" if record.dirty else "")]
    notes += check_files(record)
    notes += check_params(record, root)
    notes += check_code(record, root)
    notes += check_data(record, root)
    return notes


def comparable(path: Path) -> bytes:
    """A report file's bytes, ``provenance.json`` without the worktree-specific ``git`` and
    the machine-specific ``numerics`` (compared on their own)."""
    if path.name != PROVENANCE_FILE:
        return path.read_bytes()
    record = json.loads(path.read_text())
    record.pop("git", None)
    record.pop("numerics", None)
    return json.dumps(record, sort_keys=True).encode()


def folder_numerics(folder: Path) -> dict[str, Any] | None:
    return json.loads((folder / PROVENANCE_FILE).read_text()).get("numerics")


def compare_folders(audited: Path, rebuilt: Path, tolerance: float) -> str:
    """Compare the two report folders: the same files, byte for byte when the two runs'
    numerics match, else the seed-mean F1 of ``metrics.json`` within ``tolerance``; returns
    what was compared."""
    def files(folder: Path) -> set[str]:
        return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}

    ours, theirs = files(audited), files(rebuilt)
    for name in sorted(ours ^ theirs):
        where = "the audited folder" if name in ours else "the rebuilt folder"
        raise AuditError(f"{audited / name}: only in {where}")
    changes = numerics_differences(folder_numerics(audited), folder_numerics(rebuilt))
    if changes:
        logger.warning("%s: this machine's numerics differ from the run's (%s): seed-mean F1 "
                       "compared within %g, not byte for byte", audited, "; ".join(changes[:3]),
                       tolerance)
        metrics = audited / "metrics.json"
        moved = metrics_beyond(json.loads(metrics.read_text()),
                               json.loads((rebuilt / "metrics.json").read_text()), tolerance,
                               ACROSS_NUMERICS)
        if moved:
            raise AuditError(f"{metrics}: {moved[0]} (beyond {tolerance:g}; "
                             f"{len(moved)} in all)")
        return f"{len(ours)} files, seed-mean F1 within {tolerance:g} (numerics differ)"
    for name in sorted(ours):
        if comparable(audited / name) != comparable(rebuilt / name):
            raise AuditError(f"{audited / name}: the rebuilt file differs")
    return f"{len(ours)} files byte-identical"


def reproduce(folder: Path, run_cache: bool = True, keep: Path | None = None) -> list[str]:
    """Rebuild ``folder`` at its recorded revision and compare it byte for byte."""
    record = read_record(folder)
    root = repository_root(folder)
    relative = folder.resolve().relative_to(root)
    scratch = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="kinodyn-reproduce-"))
    worktree = scratch / "worktree"
    git(root, "worktree", "prune")  # what a killed earlier rebuild left registered
    git(root, "worktree", "add", "--detach", str(worktree), record.revision)
    try:
        outputs = {path for entry in _stage_outputs(record) for path in entry}
        for name in record.raw_files:
            source = root / name
            if name in outputs or not source.exists():
                continue  # made by a stage (simulate), or absent: the repro says so
            target = worktree / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.symlink_to(source.resolve())
        (worktree / "params.yaml").write_text(record.params_yaml, encoding="utf-8")
        dvc = dvc_executable()
        cache = root / ".dvc" / "cache"
        if cache.is_dir():
            subprocess.run([dvc, "cache", "dir", "--local", str(cache)], cwd=worktree,
                           check=True, capture_output=True)
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(worktree / "src"),
                                                            str(worktree)])}
        command = [dvc, "repro", *([] if run_cache else ["--no-run-cache"])]
        logger.info("rebuilding %s at %s in %s", relative, record.revision[:12], worktree)
        result = subprocess.run(command, cwd=worktree, env=env, capture_output=True, text=True)
        (scratch / "repro.log").write_text(result.stdout + result.stderr)
        if result.returncode != 0:
            last = (result.stdout + result.stderr).strip().splitlines()[-1:] or [""]
            raise AuditError(f"dvc repro at {record.revision[:12]} failed: {last[0]} (log: "
                             f"{scratch / 'repro.log'})")
        diff = record.params.get("diff") or {}
        tolerance = float(diff.get("numerics_tolerance", diff.get("tolerance", 0.0)))
        compared = compare_folders(folder, worktree / relative, tolerance)
        return [f"rebuilt at {record.revision[:12]}: {compared}"]
    finally:
        if keep is None:
            git(root, "worktree", "remove", "--force", str(worktree))
            shutil.rmtree(scratch, ignore_errors=True)


def _stage_outputs(record: RunRecord) -> list[set[str]]:
    return [{key.split(":", 1)[1] for key in files if key.startswith("outs:")}
            for files in record.inputs.values()]


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn audit", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path, metavar="REPORT_FOLDER",
                        help="e.g. reports/cutting")
    parser.add_argument("--reproduce", action="store_true",
                        help="also rebuild each folder at its revision and compare the bytes")
    parser.add_argument("--no-run-cache", action="store_true",
                        help="with --reproduce: rerun every stage (dvc repro --no-run-cache)")
    parser.add_argument("--keep", type=Path, default=None,
                        help="with --reproduce: build in this folder and keep it")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    for folder in args.folders:
        try:
            notes = audit(folder)
            if args.reproduce:
                notes += reproduce(folder, run_cache=not args.no_run_cache, keep=args.keep)
        except AuditError as error:
            for difference in error.differences:
                logger.error("%s: %s", folder, difference)
            return 1
        except KinodynError as error:
            logger.error("%s: %s", folder, error)
            return 1
        for note in notes:
            logger.info("%s", note)
    return 0

