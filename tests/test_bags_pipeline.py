"""A folder of bags through the real ``dvc repro`` to a report, and ``kinodyn predict --bag``.

The smoke baseline's simulated trials are written as ROS 1 bags (kinodyn.data.bagwriter) and
the dataset switched to ``smoke_bags`` (conf/dataset/smoke_bags.yaml: the smoke dataset with
``source: bag``). Its bags hold the CSV trials' rows, so ingest must write the very bytes the
CSV ingest wrote: DVC then reruns ingest (its params changed) and the report (which records
the dataset), and nothing between, which is the check. The bag replayed through the
streaming predictor gives the CSV trial's batch prediction, block for block.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import KINODYN, PROJECT_ROOT
from pipeline_copy import dvc, ran_stages

from kinodyn.config import compose_params, write_params
from kinodyn.data.bagwriter import csv_trial_tables, write_bag
from kinodyn.data.rawformat import SPLIT_FOLDERS
from kinodyn.pipeline.params import read_params

PARAMS = read_params(compose_params(PROJECT_ROOT / "conf", ["dataset=smoke_bags"]))
#: The message type of each of conf/dataset/smoke_bags.yaml's topics.
TYPES = {"/pusher/position": "geometry_msgs/msg/Vector3Stamped",
         "/pusher/wrench": "geometry_msgs/msg/WrenchStamped",
         "/pusher/f_ref": "geometry_msgs/msg/Vector3Stamped"}


def write_bags(csv_root: Path, bag_root: Path) -> list[str]:
    """Each CSV trial folder of ``csv_root`` as ``bag_root/<split>/<day>/<trial>.bag`` (a
    trial in several split folders: one bag, copied); the trial ids."""
    written: dict[str, Path] = {}
    for split in SPLIT_FOLDERS:
        for folder in sorted((csv_root / split).glob("*/*")):
            trial = f"{folder.parent.name}/{folder.name}"
            bag = bag_root / split / f"{trial}.bag"
            if trial in written:
                bag.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(written[trial], bag)
            else:
                written[trial] = write_bag(bag, csv_trial_tables(
                    folder, PARAMS.dataset.layout, PARAMS.dataset.bag.topics, TYPES), "ros1")
    return sorted(written)


@pytest.mark.slow
def test_a_folder_of_bags_through_dvc_repro_and_kinodyn_predict(smoke_copy: Path) -> None:
    project = smoke_copy
    raw = project / "data" / "raw"
    trials = write_bags(raw / "pushing_datasets", project / PARAMS.dataset.raw_dir)
    assert len(trials) == 6
    write_params(project / "params.yaml", project / "conf", ["dataset=smoke_bags"])
    log = dvc(project, "repro")
    # the rows are byte for byte the CSV ones: scale, encode, label, train ... are not rerun
    assert ran_stages(log) == {"ingest", "aggregate"}, log
    assert (project / "reports" / "smoke" / "report.md").is_file()
    metrics = json.loads((project / "reports" / "smoke" / "metrics.json").read_text())
    assert metrics["provenance"]["overrides"] == "dataset=smoke_bags"

    # kinodyn predict on a bag of a test trial, as the guide shows it, and on its CSV folder
    env = {**os.environ, "PYTHONPATH": f"{project / 'src'}{os.pathsep}{project}",
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    folder = next(p for p in sorted((raw / "pushing_datasets" / "test").glob("*/*")))
    day, trial = folder.parts[-2:]
    bag = project / "recording" / day / f"{trial}_bag.bag"  # its outputs: <day>_<trial>_bag.*
    bag.parent.mkdir(parents=True)
    shutil.copy(project / PARAMS.dataset.raw_dir / "test" / day / f"{trial}.bag", bag)
    result = subprocess.run([KINODYN, "predict", "--dataset", "smoke", "--model", "p", "--seed",
                             "0", "--bag", str(bag), "--trial", str(folder), "--out",
                             "predictions"], cwd=project, env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    out = project / "predictions"
    table = pd.read_parquet(out / f"{day}_{trial}_bag.parquet")
    assert (out / f"{day}_{trial}_bag.png").is_file() and len(table) > 0
    # the bag replayed through the stream: the CSV folder's batch prediction, block for block
    pd.testing.assert_frame_equal(table, pd.read_parquet(out / f"{day}_{trial}.parquet"),
                                  check_exact=True)
