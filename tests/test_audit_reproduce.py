"""A report leads back to its run: audit it, rebuild it at its revision, catch tampered data."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from conftest import KINODYN, BuiltProject, commit


def kinodyn(project: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": f"{project / 'src'}{os.pathsep}{project}"}
    return subprocess.run([KINODYN, *args], cwd=project, env=env,
                          capture_output=True, text=True)


@pytest.mark.slow
def test_smoke_report_is_audited_and_rebuilt_byte_for_byte(smoke_baseline: BuiltProject,
                                                           smoke_copy: Path):
    # the baseline: `kinodyn config dataset=smoke` committed (the code and params the run is
    # made from), `dvc repro`, its report committed
    assert "Running stage 'aggregate'" in smoke_baseline.repro_log
    project = smoke_copy
    audited = kinodyn(project, "audit", "reports/smoke")
    assert audited.returncode == 0, audited.stderr
    assert "overrides [dataset=smoke] compose at" in audited.stderr
    # 6 trials x 4 files (positions, forces, f_ref, joint_states), in two folders each
    assert "data/raw/pushing_datasets: 48 files as the run read them" in audited.stderr
    assert "data/raw/pushing_descriptions.csv: 1 file as the run read it" in audited.stderr

    # later work moves code and params on; the record still leads back to the run
    model_code = project / "src" / "kinodyn" / "learn" / "models.py"
    model_code.write_text(model_code.read_text() + "\n# a later change\n")
    assert kinodyn(project, "config", "encode.colormap=viridis").returncode == 0
    commit(project, "later work")
    rebuilt = kinodyn(project, "audit", "reports/smoke", "--reproduce")
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert "files byte-identical" in rebuilt.stderr

    # the data on disk is no longer what the run read
    positions = sorted((project / "data" / "raw" / "pushing_datasets" / "train").rglob(
        "positions.txt"))[0]
    positions.write_bytes(positions.read_bytes().replace(b"0", b"1", 1))
    tampered = kinodyn(project, "audit", "reports/smoke")
    assert tampered.returncode == 1
    relative = positions.relative_to(project / "data" / "raw" / "pushing_datasets").as_posix()
    assert f"data/raw/pushing_datasets/{relative}: md5 " in tampered.stderr
    assert tampered.stderr.count("\n") == 1  # one line
