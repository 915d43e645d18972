"""`kinodyn config`: checks before writing, keeps its overrides, says what it did."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from conftest import KINODYN, PROJECT_ROOT

from kinodyn.config import main, merge_overrides, override_key


@pytest.fixture()
def workspace(tmp_path: Path) -> Path:
    """conf/ as in the project and the committed params.yaml (the default composition)."""
    shutil.copytree(PROJECT_ROOT / "conf", tmp_path / "conf")
    shutil.copy(PROJECT_ROOT / "params.yaml", tmp_path / "params.yaml")
    return tmp_path


def config(workspace: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([KINODYN, "config", *args], cwd=workspace,
                          capture_output=True, text=True)


@pytest.mark.parametrize(("override", "message"), [
    ("encode.colormap=nope", "encode.colormap: unknown colormap 'nope' (any name of "
     "matplotlib.colormaps, e.g. seismic, viridis, coolwarm) (params.yaml left as it was)"),
    ("label.horizon=0", "label.horizon must be an integer >= 1, got 0 (params.yaml left as it "
     "was)"),
    ("dataset=nonexistent", "dataset=nonexistent: unknown choice 'nonexistent' for dataset "
     "(choose from cutting, pushing, pushing_joints, smoke, smoke_bags) (params.yaml left as "
     "it was)"),
])
def test_a_refused_override_is_one_line_exit_2_and_nothing_written(workspace, override, message):
    before = (workspace / "params.yaml").read_bytes()
    result = config(workspace, override)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1 and result.stderr.rstrip().endswith(message)
    assert (workspace / "params.yaml").read_bytes() == before
    assert sorted(p.name for p in workspace.iterdir()) == ["conf", "params.yaml"]  # no temp file


def test_help_exits_0(workspace):
    result = config(workspace, "--help")
    assert result.returncode == 0
    assert result.stdout.startswith("usage: kinodyn config [-h] [--reset]")


def test_overrides_accumulate_replace_and_reset(workspace, caplog):
    params = workspace / "params.yaml"
    caplog.set_level("INFO", logger="kinodyn.config")
    assert main(["--params", str(params), "--conf", str(workspace / "conf"),
                 "dataset=smoke"]) == 0
    assert main(["--params", str(params), "--conf", str(workspace / "conf"),
                 "encode.colormap=viridis"]) == 0
    written = yaml.safe_load(params.read_text())
    # the earlier choice is kept: still the smoke data, now drawn with viridis
    assert written["overrides"] == ["dataset=smoke", "encode.colormap=viridis"]
    assert (written["dataset"]["name"], written["encode"]["colormap"]) == ("smoke", "viridis")
    assert main(["--params", str(params), "--conf", str(workspace / "conf"), "--without-data",
                 "dataset=cutting"]) == 0
    assert yaml.safe_load(params.read_text())["overrides"] == ["dataset=cutting",
                                                                "encode.colormap=viridis"]
    assert main(["--params", str(params), "--conf", str(workspace / "conf"), "--reset"]) == 0
    assert params.read_bytes() == (PROJECT_ROOT / "params.yaml").read_bytes()
    # it says what it wrote: the overrides and the params hash of the committed reports
    assert caplog.messages[-1] == (
        f"{params}: overrides [], params SHA-256 "
        "ce6c2466b6d5e54d6b42d6beceb70376799c5da4a1d9d8821382871d412f4872")


def test_override_keys_and_merging():
    assert override_key("label.horizon=4") == "label.horizon"
    assert override_key("+experiment=table1") == "experiment"
    assert override_key("~trust") == "trust"
    assert merge_overrides(["dataset=cutting", "label.horizon=4"],
                           ["dataset=smoke", "+experiment=table1"]) == [
        "dataset=smoke", "label.horizon=4", "+experiment=table1"]


def test_a_real_dataset_without_its_data_is_refused_with_where_to_get_it(workspace):
    """dvc repro would end in DVC's bare `[Errno 2] No such file or directory`: config says
    it first, in the project's words."""
    before = (workspace / "params.yaml").read_bytes()
    result = config(workspace, "dataset=cutting")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1
    assert result.stderr.rstrip().endswith(
        "dataset cutting: data/raw/cutting_datasets, data/raw/dataset_descriptions.csv not "
        "there: get the authors' data with `dvc get https://github.com/imitsioni/"
        "interpretable_manipulation data/cutting_datasets -o data/raw/cutting_datasets` (and "
        "data/dataset_descriptions.csv beside it), or point dataset.raw_dir at a copy (or pass "
        "--without-data) (params.yaml left as it was)")
    assert (workspace / "params.yaml").read_bytes() == before
    assert config(workspace, "--without-data", "dataset=cutting").returncode == 0
    assert yaml.safe_load((workspace / "params.yaml").read_text())["dataset"]["name"] == (
        "cutting")


@pytest.mark.slow
def test_restore_puts_the_workspace_back_after_a_failed_experiment(smoke_copy: Path) -> None:
    """`dvc exp run -S encode.colormap=virdis` fails in the encode stage after DVC wrote the
    override into params.yaml, so the next plain `dvc repro` fails too; `kinodyn config --restore`
    (docs/experiments.md) is the one command back."""
    from pipeline_copy import dvc_executable

    committed = (smoke_copy / "params.yaml").read_bytes()
    failed = subprocess.run([dvc_executable(), "exp", "run", "-S", "encode.colormap=virdis"],
                            cwd=smoke_copy, capture_output=True, text=True)
    assert failed.returncode != 0
    assert "unknown colormap 'virdis'" in failed.stdout + failed.stderr
    assert "virdis" in (smoke_copy / "params.yaml").read_text()
    changed = subprocess.run([dvc_executable(), "status"], cwd=smoke_copy, capture_output=True,
                             text=True)
    assert "encode.colormap" in changed.stdout
    restored = config(smoke_copy, "--restore")
    assert restored.returncode == 0, restored.stderr
    assert (smoke_copy / "params.yaml").read_bytes() == committed
    status = subprocess.run([dvc_executable(), "status"], cwd=smoke_copy, capture_output=True,
                            text=True)
    assert status.stdout.strip() == "Data and pipelines are up to date."
