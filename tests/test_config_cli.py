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
     "(choose from cutting, pushing, pushing_joints, smoke) (params.yaml left as it was)"),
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
    assert main(["--params", str(params), "--conf", str(workspace / "conf"),
                 "dataset=cutting"]) == 0
    assert yaml.safe_load(params.read_text())["overrides"] == ["dataset=cutting",
                                                                "encode.colormap=viridis"]
    assert main(["--params", str(params), "--conf", str(workspace / "conf"), "--reset"]) == 0
    assert params.read_bytes() == (PROJECT_ROOT / "params.yaml").read_bytes()
    # it says what it wrote: the overrides and the params hash of the committed reports
    assert caplog.messages[-1] == (
        f"{params}: overrides [], params SHA-256 "
        "b068fcd4ac5a6346b502fc5bbce6fcbf2a6ade969a34582a6726dba4cd2e12b2")


def test_override_keys_and_merging():
    assert override_key("label.horizon=4") == "label.horizon"
    assert override_key("+experiment=table1") == "experiment"
    assert override_key("~trust") == "trust"
    assert merge_overrides(["dataset=cutting", "label.horizon=4"],
                           ["dataset=smoke", "+experiment=table1"]) == [
        "dataset=smoke", "label.horizon=4", "+experiment=table1"]
