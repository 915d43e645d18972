"""docs/own-data.md followed literally: its files, its commands, a dataset of four features.

The config files and commands are read from the guide itself, so the recipe cannot drift from
what works. The trials are simulated pushing trials (the simulator's format is the authors'),
described in the guide's minimal descriptions format and read with the guide's four features.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import KINODYN, PROJECT_ROOT
from pipeline_copy import copy_project

from kinodyn.data.simulated_files import DATASET_FOLDER, write_pushing_dataset

GUIDE = PROJECT_ROOT / "docs" / "own-data.md"


def guide() -> str:
    text = GUIDE.read_text()
    assert text.startswith("# Your own data\n")
    return text


def fenced_blocks(section: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", section, flags=re.S)


def recipe_files(section: str) -> dict[str, str]:
    """``{conf path: text}`` of the guide's YAML blocks that start ``# conf/….yaml`` (after a
    ``# @package`` line, which Hydra reads only above any other comment)."""
    files = {}
    for block in fenced_blocks(section, "yaml"):
        match = re.match(r"(?:# @package \S+\n)?# (conf/\S+\.yaml)", block)
        if match:
            files[match.group(1)] = block
    return files


def test_the_recipe_is_one_dataset_file_and_its_features():
    assert sorted(recipe_files(guide())) == [
        "conf/dataset/mine.yaml", "conf/features/mine.yaml"]


def test_the_recipe_runs_one_command_block_config_then_repro():
    (commands,) = fenced_blocks(guide(), "bash")
    assert commands.strip().splitlines() == ["kinodyn config dataset=mine", "dvc repro"]


@pytest.mark.slow
def test_the_readme_recipe_runs_on_a_four_feature_dataset(tmp_path):
    section = guide()
    project = copy_project(tmp_path / "repo", None)
    for name, text in recipe_files(section).items():
        (project / name).write_text(text)
    # step 1: six trials in train/ and test/ (and the generalization folders, which the
    # recipe's generalization_split: null leaves unread)
    write_pushing_dataset(tmp_path / "sim", seed=0, n_trials=6, held_out="felt")
    raw = project / "data" / "raw" / "mine_datasets"
    shutil.move(tmp_path / "sim" / DATASET_FOLDER, raw)
    trials = sorted({f"{day.name}/{trial.name}" for folder in ("train", "test")
                     for day in (raw / folder).iterdir() for trial in day.iterdir()})
    assert len(trials) == 6
    # step 2: the minimal descriptions format, objects alternating
    lines = ["Folder name;Object"] + [f"{t};{('sponge', 'wood')[i % 2]}"
                                      for i, t in enumerate(trials)]
    (project / "data" / "raw" / "mine_descriptions.csv").write_text("\r\n".join(lines) + "\r\n")
    subprocess.run(["git", "add", "-A"], cwd=project, check=True, capture_output=True)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm",
                    "my dataset's config"], cwd=project, check=True, capture_output=True)

    # step 4: the guide's commands, as written
    env = {**os.environ, "PYTHONPATH": f"{project / 'src'}{os.pathsep}{project}",
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    (commands,) = fenced_blocks(section, "bash")
    for command in commands.strip().splitlines():
        result = subprocess.run(command, shell=True, cwd=project,
                                env=env, capture_output=True,
                                text=True)  # noqa: S602 - the guide's own command line
        assert result.returncode == 0, f"{command}:\n{(result.stdout + result.stderr)[-3000:]}"

    report = (project / "reports" / "mine" / "report.md").read_text()
    assert "Δp_y" in report and "q̇_1" in report
    metrics = json.loads((project / "reports" / "mine" / "metrics.json").read_text())
    assert sorted(metrics["scores"]) == ["mine_c", "mine_gen_wood"]
    assert metrics["provenance"]["seeds"] == "0"  # the dataset's own seeds
    assert metrics["provenance"]["overrides"] == "dataset=mine"
    audit = subprocess.run([KINODYN, "audit", "reports/mine"], cwd=project,
                           env=env, capture_output=True, text=True)
    assert audit.returncode == 0, audit.stderr
