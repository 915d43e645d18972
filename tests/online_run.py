"""A pipeline checkout in a temporary folder, with the real cutting data and trained runs in
it: what ``dvc repro`` leaves (params.yaml, dvc.yaml, data/processed/scalers.json,
models/<run>.safetensors), made by the stages in-process and one epoch of training per run."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import yaml
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.learn.experiment import run_specs, train_run
from kinodyn.pipeline.params import read_params
from stages import encode, ingest, label, scale


def pipeline_checkout(root: Path, data: Path, runs: dict[str, str]) -> Path:
    """``root`` as a reproduced cutting pipeline; ``runs`` model key -> architecture, each
    trained one epoch with seed 0 (prediction's equalities do not depend on the model's
    quality)."""
    composed = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    composed["dataset"].update(raw_dir=str(data / "cutting_datasets"),
                               descriptions=str(data / "dataset_descriptions.csv"))
    # one epoch, seed 0, the last epoch kept: the params say so, as the checkpoints' identity
    # must be the params' runs (kinodyn.learn.identity)
    composed["train"].update(seeds=[0], selection="last")
    for key in runs:
        composed["models"][key]["epochs"] = 1
    root.mkdir(parents=True, exist_ok=True)
    (root / "params.yaml").write_text(yaml.safe_dump(composed, allow_unicode=True))
    shutil.copy(PROJECT_ROOT / "dvc.yaml", root / "dvc.yaml")
    params = read_params(composed)
    interim, processed = root / "data" / "interim", root / "data" / "processed"
    ingest.main(params, interim / "rows.parquet", interim / "trials.parquet",
                interim / "splits.json")
    scale.main(params, interim / "rows.parquet", interim / "splits.json",
               processed / "scalers.json")
    encode.main(params, interim / "rows.parquet", interim / "splits.json",
                processed / "scalers.json", processed / "images")
    label.main(params, interim / "rows.parquet", interim / "splits.json",
               processed / "labels.parquet")
    labels = pd.read_parquet(processed / "labels.parquet")
    specs = {spec.model: spec for spec in run_specs(params)}
    for key, architecture in runs.items():
        spec = specs[key]
        assert spec.architecture == architecture, (key, spec.architecture)
        train_run(spec, processed / "images", labels, spec.run.checkpoint(root / "models"))
    return root
