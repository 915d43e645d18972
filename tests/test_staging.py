"""The report folder is replaced as a whole or not at all (kinodyn.pipeline.staging): a failed
or killed run leaves the previous folder, a kill's staging folder is removed by the next run,
and the record lists every file of the folder with its SHA-256."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import PROJECT_ROOT

from kinodyn.pipeline.artifacts import write_text
from kinodyn.pipeline.digests import file_sha256
from kinodyn.pipeline.staging import debris, staged_folder


def previous_run(folder: Path) -> None:
    """A report folder as a finished run and the train stage left it."""
    (folder / "figures").mkdir(parents=True)
    (folder / "training").mkdir()
    (folder / "report.md").write_text("old\n")
    (folder / "figures" / "stale.png").write_bytes(b"old")
    (folder / "training" / "p-s0.tsv").write_text("epoch\n1\n")
    (folder / "provenance.json").write_text('{"run": "old"}\n')


def write_run(staged, folder: Path) -> None:
    (staged.path / "figures").mkdir()
    (staged.path / "report.md").write_text("new\n")
    (staged.path / "figures" / "a.png").write_bytes(b"new")
    staged.set_record(folder / "provenance.json", {"run": "new"})


def test_a_finished_run_replaces_its_outputs_and_records_every_file(tmp_path: Path) -> None:
    folder = tmp_path / "reports" / "mine"
    previous_run(folder)
    with staged_folder(folder, "aggregate") as staged:
        write_run(staged, folder)
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert files == ["figures/a.png", "provenance.json", "report.md", "training/p-s0.tsv"]
    record = json.loads((folder / "provenance.json").read_text())
    assert record == {"run": "new", "files": {
        "figures/a.png": file_sha256(folder / "figures" / "a.png"),
        # `printf 'new\n' | sha256sum`
        "report.md": "7aa7a5359173d05b63cfd682e3c38487f3cb4f7f1d60659fe59fab1505977d4c",
        "training/p-s0.tsv": file_sha256(folder / "training" / "p-s0.tsv")}}
    assert debris(folder) == []


def test_a_failed_run_leaves_the_previous_folder_as_it_was(tmp_path: Path) -> None:
    folder = tmp_path / "reports" / "mine"
    previous_run(folder)
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    with pytest.raises(RuntimeError, match="a figure failed"), \
            staged_folder(folder, "aggregate") as staged:
        write_run(staged, folder)
        raise RuntimeError("a figure failed")
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before
    assert debris(folder) == []


KILLED = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from kinodyn.pipeline.staging import staged_folder
    folder = Path(sys.argv[1])
    with staged_folder(folder, "aggregate") as staged:
        (staged.path / "report.md").write_text("half\\n")
        os.kill(os.getpid(), signal.SIGKILL)
""")


def test_a_kill_leaves_the_previous_folder_and_the_next_run_removes_the_debris(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    folder = tmp_path / "reports" / "mine"
    previous_run(folder)
    result = subprocess.run([sys.executable, "-c", KILLED, str(folder)], cwd=PROJECT_ROOT,
                            env={**os.environ, "PYTHONPATH": str(PROJECT_ROOT / "src")})
    assert result.returncode == -signal.SIGKILL
    assert (folder / "report.md").read_text() == "old\n"  # the previous run's, whole
    left = debris(folder)
    assert [p.name for p in left] == [f".mine.aggregate-{p.name.split('-')[1]}" for p in left]
    assert len(left) == 1 and left[0].name.endswith(".partial")
    # git would not pick it up (.gitignore)
    ignored = subprocess.run(["git", "check-ignore", "-q", "--no-index",
                              f"reports/{left[0].name}/report.md"], cwd=PROJECT_ROOT)
    assert ignored.returncode == 0
    (folder / ".provenance.json.abc.tmp").write_text("{")  # a temporary file killed mid-write
    with staged_folder(folder, "aggregate") as staged:
        write_run(staged, folder)
    assert debris(folder) == []
    assert sorted(r.getMessage().split(", ")[0].rsplit("/", 1)[1] for r in caplog.records
                  if r.levelname == "WARNING") == [".mine.aggregate-" + left[0].name.split(
                      "-")[1], ".provenance.json.abc.tmp"]
    assert (folder / "report.md").read_text() == "new\n"


KILLED_WRITE = textwrap.dedent("""
    import os, signal, sys
    from kinodyn.pipeline.artifacts import atomic_path
    with atomic_path(sys.argv[1]) as tmp:
        tmp.write_text("half")
        os.kill(os.getpid(), signal.SIGKILL)
""")


def test_a_killed_write_of_a_file_leaves_a_temporary_file_the_next_write_removes(
        tmp_path: Path) -> None:
    """data/interim/rows.parquet's folder is not a DVC output that DVC would clear: the next
    write of the same file removes what the killed one left."""
    target = tmp_path / "interim" / "rows.parquet"
    target.parent.mkdir()
    target.write_text("previous")
    result = subprocess.run([sys.executable, "-c", KILLED_WRITE, str(target)],
                            env={**os.environ, "PYTHONPATH": str(PROJECT_ROOT / "src")})
    assert result.returncode == -signal.SIGKILL
    (left,) = target.parent.glob(".rows.parquet.*.tmp")
    assert target.read_text() == "previous"
    (target.parent / ".other.json.x.tmp").write_text("")  # another file's: not this write's
    write_text(target, "new")
    assert sorted(p.name for p in target.parent.iterdir()) == [".other.json.x.tmp",
                                                              "rows.parquet"]
    assert target.read_text() == "new" and not left.exists()
