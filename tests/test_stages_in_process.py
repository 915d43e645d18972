"""A stage's main takes its params and paths: the data stages, called in-process."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
from conftest import PROJECT_ROOT
from rawfactory import minimal_trials, write_dataset

from kinodyn.config import compose_params
from kinodyn.pipeline.params import read_params
from stages import encode, ingest, label, scale


def test_data_stages_in_process(tmp_path: Path) -> None:
    raw_dir = write_dataset(tmp_path / "raw", minimal_trials(n_rows=60))
    composed = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    composed["dataset"].update(raw_dir=str(raw_dir),
                               descriptions=str(tmp_path / "raw" / "dataset_descriptions.csv"))
    params = read_params(composed)
    out = tmp_path / "out"
    ingest.main(params, out / "rows.parquet", out / "trials.parquet", out / "splits.json")
    scale.main(params, out / "rows.parquet", out / "splits.json", out / "scalers.json")
    encode.main(params, out / "rows.parquet", out / "splits.json", out / "scalers.json",
                out / "images")
    label.main(params, out / "rows.parquet", out / "splits.json", out / "labels.parquet")
    splits = json.loads((out / "splits.json").read_text())
    labels = pd.read_parquet(out / "labels.parquet")
    assert sorted(p.name for p in (out / "images").iterdir()) == sorted(
        f"{name}.npz" for name in splits)
    # docs/pipeline.md item 5: floor(60 / 10) - 1 - H samples per trial, H = 3 on random
    for side in ("train", "test"):
        random = labels[(labels["split"] == "random") & (labels["side"] == side)]
        assert len(random) == 2 * len(splits["random"][side])
        assert set(random["horizon"]) == {3}
