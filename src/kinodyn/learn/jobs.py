"""The train stage's jobs in two halves, for :func:`kinodyn.pipeline.parallel.parallel_then`.

A job is one group of :func:`kinodyn.learn.experiment.ensembles`. A run that trains alone under
``selection: refit`` (a ConvLSTM) trains twice: :func:`first_half` chooses the number of epochs
on its validation trials, :func:`second_half` trains again from the same initial weights on
every training trial and writes the checkpoint. As separate tasks, a seed's second training
starts on whichever worker frees first (docs/performance.md has what it saves). Every other job
trains in :func:`first_half` and :func:`second_half` passes its curves on. Each half is the
computation :func:`kinodyn.learn.experiment.train_run` does, in the same order from the same
seeds, so the checkpoints are byte-identical to it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from kinodyn.learn.experiment import (
    RunSpec,
    finish_run,
    prepare_run,
    train_ensemble_runs,
    train_prepared,
    train_refit,
    trains_one_by_one,
)
from kinodyn.learn.training import TrainResult
from kinodyn.pipeline.artifacts import read_parquet

Curves = list[list[dict[str, Any]]]


def splits_in_two(group: list[RunSpec]) -> bool:
    """Whether ``group`` trains run by run under ``selection: refit``
    (:func:`~kinodyn.learn.experiment.trains_one_by_one`)."""
    return trains_one_by_one(group) and all(spec.selection == "refit" for spec in group)


def first_half(group: list[RunSpec], images: Path, labels: Path,
               models: Path) -> list[TrainResult] | Curves:
    """A refit group's first trainings (per run its :class:`TrainResult`, whose curve and
    chosen epoch the second half keeps); any other group trained whole, its checkpoints
    written (its curves)."""
    torch.set_num_threads(1)
    table = read_parquet(labels)
    if not splits_in_two(group):
        return train_ensemble_runs(group, images, table,
                                   [spec.run.checkpoint(models) for spec in group])
    return [train_prepared([prepare_run(spec, images, table)], refit=False)[0]
            for spec in group]


def second_half(group: list[RunSpec], images: Path, labels: Path, models: Path,
                first: list[TrainResult] | Curves) -> Curves:
    """A refit group's second trainings after :func:`first_half`'s, checkpoints written; any
    other group's curves as :func:`first_half` returned them."""
    if not splits_in_two(group):
        return first  # type: ignore[return-value]
    torch.set_num_threads(1)
    table = read_parquet(labels)
    curves = []
    for spec, result in zip(group, first, strict=True):
        assert isinstance(result, TrainResult)
        (again,), (kept,) = train_refit([prepare_run(spec, images, table)], [result])
        curves.append(finish_run(again, kept, spec.run.checkpoint(models)))
    return curves
