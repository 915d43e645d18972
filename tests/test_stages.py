"""Stages as a user runs them: a bad input stops with one located line and writes nothing."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml
from conftest import PROJECT_ROOT
from rawfactory import data_line, minimal_trials, set_cell, write_dataset

from kinodyn.config import compose_params


def stage_project(tmp_path: Path) -> Path:
    """A folder with params.yaml pointing at a synthetic raw dataset of 60-row trials."""
    raw_dir = write_dataset(tmp_path / "raw", minimal_trials(n_rows=60))
    params = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    params["dataset"]["raw_dir"] = str(raw_dir)
    params["dataset"]["descriptions"] = str(tmp_path / "raw" / "dataset_descriptions.csv")
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    return raw_dir


def run_stage_module(project: Path, stage: str, *args: str) -> subprocess.CompletedProcess[str]:
    """``python -m stages.<stage> ARGS`` in ``project``, as dvc.yaml's command line runs it."""
    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT)}
    return subprocess.run([sys.executable, "-m", f"stages.{stage}", *args], cwd=project, env=env,
                          capture_output=True, text=True)


def run_ingest(project: Path) -> subprocess.CompletedProcess[str]:
    return run_stage_module(project, "ingest", "--rows", "out/rows.parquet",
                            "--trials", "out/trials.parquet", "--splits", "out/splits.json")


def test_ingest_stage_writes_its_three_outputs(tmp_path):
    stage_project(tmp_path)
    result = run_ingest(tmp_path)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "rows.parquet", "splits.json", "trials.parquet"]


def test_bad_cell_stops_ingest_with_one_located_line_and_keeps_old_outputs(tmp_path):
    raw_dir = stage_project(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "rows.parquet").write_bytes(b"previous complete output")
    positions = raw_dir / "train" / "06_05" / "02" / "positions.txt"
    set_cell(positions, data_line(3), "field.vector.z", "abc")
    result = run_ingest(tmp_path)
    assert result.returncode == 1
    assert ("trial 06_05/02, positions.txt, line 5, column 'field.vector.z': non-numeric cell "
            "'abc'") in result.stderr
    assert "Traceback" not in result.stderr
    # nothing new is written, the previous output is untouched, no temporary file is left
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["rows.parquet"]
    assert (tmp_path / "out" / "rows.parquet").read_bytes() == b"previous complete output"


def run_label(project: Path) -> subprocess.CompletedProcess[str]:
    return run_stage_module(project, "label", "--rows", "out/rows.parquet",
                            "--splits", "out/splits.json", "--out", "out/labels.parquet")


def test_short_trial_stops_label_not_ingest(tmp_path):
    """The trial-length check is where the horizon is used, so H reruns label, not ingest."""
    raw_dir = write_dataset(tmp_path / "raw", {**minimal_trials(n_rows=60),
                                              "12_05/09": {"folders": ("train",),
                                                           "object": "carrot", "n_rows": 49}})
    params = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    params["dataset"].update(raw_dir=str(raw_dir),
                             descriptions=str(tmp_path / "raw" / "dataset_descriptions.csv"))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    assert run_ingest(tmp_path).returncode == 0
    result = run_label(tmp_path)
    assert result.returncode == 1
    # the random split's H = 3, M = 10: 5 blocks = 50 rows (its leave-one-object-out folds,
    # H = 2, need 40 and pass)
    assert ("trial 12_05/09, positions.txt, line 50: trial has 49 rows, fewer than the 50 "
            "needed for one sample (H + 2 = 5 blocks of M = 10)") in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out" / "labels.parquet").exists()
