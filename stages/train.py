"""Stage train: every model of params' `models`, once per seed, as vectorised ensembles (runs
that share architecture, epochs, batch size and precision train together,
:mod:`kinodyn.learn.ensemble`) in parallel processes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinodyn.learn.experiment import (
    RunSpec,
    ensembles,
    longest_first,
    run_specs,
    train_ensemble_runs,
)
from kinodyn.pipeline.artifacts import read_parquet, write_tsv
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.stage import run_stage
from kinodyn.pipeline.vocabulary import Params


def train_group(specs: list[RunSpec], images: Path, labels: Path, models: Path
                ) -> list[list[dict[str, Any]]]:
    return train_ensemble_runs(specs, images, read_parquet(labels),
                               [spec.run.checkpoint(models) for spec in specs])


def main(params: Params, images: Path, labels: Path, models: Path, curves: Path) -> None:
    """Write ``models``/<run>.safetensors and the per-epoch curves ``curves``/<run>.tsv."""
    assert params.train is not None  # the stage's params (dvc.yaml)
    groups = ensembles(longest_first(run_specs(params)), params.train.workers)
    results = parallel_map(train_group, [(group, images, labels, models) for group in groups],
                           params.train.workers)
    for group, curves_of_group in zip(groups, results, strict=True):
        for spec, curve in zip(group, curves_of_group, strict=True):
            write_tsv(spec.run.curve(curves), curve)


if __name__ == "__main__":
    run_stage(main, "images", "labels", "models", "curves")
