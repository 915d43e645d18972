"""Stage train: every model of params' `models`, once per seed, in parallel processes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinodyn.learn.experiment import RunSpec, longest_first, run_specs, train_run
from kinodyn.pipeline.artifacts import read_parquet, write_tsv
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.stage import run_stage
from kinodyn.pipeline.vocabulary import Params


def train_one(spec: RunSpec, images: Path, labels: Path, models: Path) -> list[dict[str, Any]]:
    return train_run(spec, images, read_parquet(labels), spec.run.checkpoint(models))


def main(params: Params, images: Path, labels: Path, models: Path, curves: Path) -> None:
    """Write ``models``/<run>.safetensors and the per-epoch curves ``curves``/<run>.tsv."""
    assert params.train is not None  # the stage's params (dvc.yaml)
    specs = longest_first(run_specs(params))
    results = parallel_map(train_one, [(s, images, labels, models) for s in specs],
                           params.train.workers)
    for spec, curve in zip(specs, results, strict=True):
        write_tsv(spec.run.curve(curves), curve)


if __name__ == "__main__":
    run_stage(main, "images", "labels", "models", "curves")
