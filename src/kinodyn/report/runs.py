"""What the report reads: every run's predictions and display maps, per side, and its
training curve (the gradcam and train stages' outputs), as typed values."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinodyn.errors import ArtifactError
from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import RunSpec, run_specs
from kinodyn.pipeline.artifacts import read_npz, read_tsv
from kinodyn.pipeline.params import Params

SIDES = ("train", "test")


@dataclass(frozen=True)
class SideResult:
    """One side of one run: labels, predictions ``(N,)``, display maps ``(N, L, M)``."""

    label: np.ndarray
    predicted: np.ndarray
    maps: np.ndarray
    trial: np.ndarray
    block: np.ndarray
    image_index: np.ndarray


@dataclass(frozen=True)
class RunResult:
    spec: RunSpec
    sides: dict[str, SideResult]


def load_run(
    spec: RunSpec, explanations: dict[str, np.ndarray], size: tuple[int, int]
) -> RunResult:
    """Display maps and predictions of a run from its gradcam arrays."""
    sides = {}
    for side in SIDES:
        sides[side] = SideResult(
            label=explanations[f"{side}_label"], predicted=explanations[f"{side}_predicted"],
            maps=display_maps(explanations[f"{side}_raw_map"], size),
            trial=explanations[f"{side}_trial"], block=explanations[f"{side}_block"],
            image_index=explanations[f"{side}_image_index"])
    return RunResult(spec, sides)


#: The columns of a training curve that the report reads.
CURVE_COLUMNS: tuple[str, ...] = ("epoch", "train_loss", "val_macro_f1", "selected")


def load_inputs(
    params: Params, images: Path, explanations: Path, curves: Path,
) -> tuple[list[RunResult], dict[str, np.ndarray], dict[str, list[dict[str, Any]]]]:
    """What the report reads: every run (:func:`load_run`), each split's test visual images and
    each run's per-epoch curve records (keyed by run name)."""
    specs = run_specs(params)
    size = (len(params.dataset.layout), params.encode.block_size)
    runs = [load_run(spec, read_npz(spec.run.explanation(explanations)), size)
            for spec in specs]
    visual = {split: read_npz(images / f"{split}.npz")["test_visual"]
              for split in sorted({spec.split for spec in specs})}
    histories = {spec.run_id: _curve(spec.run.curve(curves)) for spec in specs}
    return runs, visual, histories


def _curve(path: Path) -> list[dict[str, Any]]:
    """The per-epoch records of one run's training curve (the train stage's TSV)."""
    table = read_tsv(path)
    missing = [c for c in CURVE_COLUMNS if c not in table.columns]
    if missing:
        raise ArtifactError(f"{path}: not a training curve (no column {', '.join(missing)})")
    return table.to_dict(orient="records")


def by_model(runs: list[RunResult]) -> dict[str, list[RunResult]]:
    grouped: dict[str, list[RunResult]] = {}
    for run in runs:
        grouped.setdefault(run.spec.model, []).append(run)
    return grouped
