"""`dvc repro` killed with SIGKILL mid-epoch: its train stage ends with it (nothing of it
writes on into the next run's folders), and the rerun gives what an uninterrupted run gives."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from conftest import BuiltProject
from pipeline_copy import copy_built, dvc, dvc_executable
from test_parallel import alive, survivors_of_killing


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (its children, theirs, ...), from /proc."""
    found = []
    for children in Path(f"/proc/{pid}/task").glob("*/children"):
        for child in map(int, children.read_text().split()):
            found += [child, *descendants(child)]
    return found


def reduce_to_one_model(project) -> None:
    path = project / "params.yaml"
    params = yaml.safe_load(path.read_text())
    params["models"] = {"c1": {**params["models"]["c1"], "epochs": 3}}
    params["train"].update(seeds=[0], workers=1)
    # the trust study may only name configured models (the schema checks it before any stage)
    params["trust"].update(models=["c1"], reduction_reference="c1")
    path.write_text(yaml.safe_dump(params, sort_keys=False))


@pytest.mark.slow
def test_sigkill_mid_epoch_then_repro_equals_an_uninterrupted_run(
        cutting_data_stages: BuiltProject, tmp_path):
    # a copy of the session's cutting project (real data, composed, data stages run)
    project = copy_built(cutting_data_stages.root, tmp_path / "repo")
    reduce_to_one_model(project)
    dvc(project, "repro", "label", "encode")
    # SHELL=/bin/sh: DVC runs the stage as `/bin/sh -c cmd`, and dash stays between the two
    process = subprocess.Popen([dvc_executable(), "repro", "train"], cwd=project,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True, env={**os.environ, "SHELL": "/bin/sh"})
    assert process.stdout is not None
    seen = []
    deadline = time.monotonic() + 120
    for line in process.stdout:  # the first epoch has ended: the run is mid-training
        seen.append(line)
        if "epoch 1/3" in line or time.monotonic() > deadline:
            break
    stage = descendants(process.pid)  # the shell and the train stage it runs
    try:
        assert stage and all(alive(pid) for pid in stage)
        assert survivors_of_killing(process, stage) == []  # dvc alone is killed
    finally:  # whatever happened, leave no process of this test behind
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:  # the group is gone: every process of it has ended
            pass
        process.wait()
    assert any("epoch 1/3" in line for line in seen), "".join(seen)
    checkpoint = project / "models" / "c1-s0.safetensors"
    # killed before the end: nothing that looks complete (a stage left running after dvc was
    # killed finishes its three epochs inside the 20 s above and writes it)
    assert not checkpoint.exists()
    assert "train" in dvc(project, "status", "train")

    dvc(project, "repro", "train")
    resumed = checkpoint.read_bytes()
    assert sorted(p.name for p in (project / "models").iterdir()) == ["c1-s0.safetensors"]
    dvc(project, "repro", "--force", "--single-item", "train")
    assert checkpoint.read_bytes() == resumed
    assert "up to date" in dvc(project, "status", "train")
