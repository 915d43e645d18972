"""The train stage's jobs in two halves, for :func:`kinodyn.pipeline.parallel.parallel_then`.

A job is one group of :func:`kinodyn.learn.experiment.ensembles`. A run that trains alone under
``selection: refit`` (a ConvLSTM) trains twice: :func:`first_half` chooses the number of
epochs on its validation trials, :func:`second_half` trains again from the same initial weights
on every training trial and writes the checkpoint. As separate tasks, a seed's second training
starts on whichever worker frees first (3 % off the cutting train stage in CI, README
"Performance"). Every other job trains in :func:`first_half` and :func:`second_half` passes its
curves on. Each half is the computation :func:`kinodyn.learn.experiment.train_run` does, in the
same order from the same seeds, so the checkpoints are byte-identical to it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from kinodyn.learn.experiment import (
    VECTORISED,
    RunSpec,
    finish_run,
    prepare_run,
    refit_inputs,
    train_ensemble_runs,
    train_prepared,
)
from kinodyn.learn.training import EpochRecord, TrainResult
from kinodyn.pipeline.artifacts import read_parquet

logger = logging.getLogger(__name__)

Curves = list[list[dict[str, Any]]]


@dataclass(frozen=True)
class EpochChoice:
    """What a refit run's first training hands to its second: the curve and the chosen
    number of epochs (its weights are not kept)."""

    history: list[EpochRecord]
    selected_epoch: int


def splits_in_two(group: list[RunSpec]) -> bool:
    """Whether ``group`` is one run trained alone under ``selection: refit``."""
    return (len(group) == 1 or group[0].architecture not in VECTORISED) and all(
        spec.selection == "refit" for spec in group)


def first_half(group: list[RunSpec], images: Path, labels: Path,
               models: Path) -> list[EpochChoice] | Curves:
    """A refit-alone group's first trainings (:class:`EpochChoice` per run); any other group
    trained whole, its checkpoints written (its curves)."""
    torch.set_num_threads(1)
    table = read_parquet(labels)
    if not splits_in_two(group):
        return train_ensemble_runs(group, images, table,
                                   [spec.run.checkpoint(models) for spec in group])
    choices = []
    for spec in group:
        (result,) = train_prepared([prepare_run(spec, images, table)], refit=False)
        choices.append(EpochChoice(result.history, result.selected_epoch))
    return choices


def second_half(group: list[RunSpec], images: Path, labels: Path, models: Path,
                first: list[EpochChoice] | Curves) -> Curves:
    """A refit-alone group's second trainings from :func:`first_half`'s choices, checkpoints
    written; any other group's curves as :func:`first_half` returned them."""
    if not splits_in_two(group):
        return first  # type: ignore[return-value]
    torch.set_num_threads(1)
    table = read_parquet(labels)
    curves = []
    for spec, choice in zip(group, first, strict=True):
        assert isinstance(choice, EpochChoice)
        again = refit_inputs(prepare_run(spec, images, table), choice.selected_epoch)
        (second,) = train_prepared([again], refit=True)
        logger.info("refit on every training trial: %s %d epochs", spec.run_id,
                    choice.selected_epoch)
        curves.append(finish_run(again, TrainResult(second.state_dict, choice.history,
                                                    choice.selected_epoch),
                                 spec.run.checkpoint(models)))
    return curves
