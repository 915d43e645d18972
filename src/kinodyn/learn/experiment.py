"""Training the paper's models on the encoded splits (the train stage).

A *run* is one model configuration (``models.<key>`` in params) trained with one seed. Its
inputs come from the encode and label stages' outputs; only the ``train`` side of a split is
read for training and model selection — the test side is read by the gradcam stage alone
(:mod:`kinodyn.explain.maps`).
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from kinodyn.learn.checkpoints import save_checkpoint
from kinodyn.learn.models import model_input_kind
from kinodyn.learn.sequences import sequence_inputs
from kinodyn.learn.training import (
    TrainConfig,
    seeded_model,
    split_validation_trials,
    train_classifier,
)
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.vocabulary import Params

logger = logging.getLogger(__name__)

SEQUENCE_LENGTH = 3  # EventNetCLSTM sees blocks k-2, k-1, k (docs/pipeline.md item 11)


@dataclass(frozen=True)
class Run:
    """One model key trained with one seed: the identity of a run.

    Its files are named by :attr:`name` (``c1-s0``): ``models/c1-s0.safetensors``,
    ``explanations/c1-s0.npz``, ``training/c1-s0.tsv``. This is the one place that spells the
    name; nothing parses it back.
    """

    model: str
    seed: int

    @property
    def name(self) -> str:
        return f"{self.model}-s{self.seed}"

    def checkpoint(self, models: Path) -> Path:
        return models / f"{self.name}.safetensors"

    def explanation(self, folder: Path) -> Path:
        return folder / f"{self.name}.npz"

    def curve(self, folder: Path) -> Path:
        return folder / f"{self.name}.tsv"


@dataclass(frozen=True)
class RunSpec:
    """One model trained with one seed, and how (:attr:`run` is its identity)."""

    model: str
    seed: int
    architecture: str
    split: str
    learning_rate: float
    epochs: int
    batch_size: int
    selection: str
    validation_fraction: float
    precision: str = "float32"

    @property
    def run(self) -> Run:
        return Run(self.model, self.seed)

    @property
    def run_id(self) -> str:
        """The run's name, ``<model>-s<seed>`` (:attr:`Run.name`)."""
        return self.run.name

    @property
    def init_seed(self) -> int:
        """Seed of initialisation and shuffling, distinct per model: C1 and C2 differ in their
        random initialisation even under the same seed, as in the paper."""
        digest = hashlib.sha256(f"{self.model}:{self.seed}".encode()).digest()
        return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


def run_specs(params: Params) -> list[RunSpec]:
    """Every (model, seed) of params' ``models`` and ``train.seeds``, in a fixed order."""
    train, models = params.train, params.models
    assert train is not None and models is not None  # a stage that trains reads both
    return [
        RunSpec(model=key, seed=seed, architecture=config.architecture, split=config.split,
                learning_rate=config.learning_rate, epochs=config.epochs,
                batch_size=train.batch_size, selection=train.selection,
                validation_fraction=train.validation_fraction, precision=config.precision)
        for key, config in models.items() for seed in train.seeds
    ]


def longest_first(specs: list[RunSpec]) -> list[RunSpec]:
    """``specs`` with the slow ConvLSTM runs first (stable otherwise), so that with two workers
    the CNN runs fill the other one meanwhile."""
    return sorted(specs, key=lambda spec: spec.architecture != "eventnet_clstm")


@dataclass(frozen=True)
class SideInputs:
    """Network inputs of one side of a split for one architecture.

    ``x`` ``(N, 3, L, M)`` (images) or ``(N, 3, 3, L, M)`` (sequences, oldest first); ``y``,
    ``trial``, ``block``, ``image_index`` ``(N,)``. For sequences, samples whose block has no
    two predecessors in its trial are left out.
    """

    x: np.ndarray
    y: np.ndarray
    trial: np.ndarray
    block: np.ndarray
    image_index: np.ndarray


def side_inputs(
    frames: np.ndarray, labels: pd.DataFrame, architecture: str
) -> SideInputs:
    """Inputs from one side's encoded ``frames`` ``(B, 3, L, M)`` and its label rows."""
    index = labels["image_index"].to_numpy(np.int64)
    block = labels["block"].to_numpy(np.int64)
    keep = np.ones(len(index), dtype=bool)
    if model_input_kind(architecture) == "sequence":
        x, keep = sequence_inputs(frames, index, block, SEQUENCE_LENGTH)
    else:
        x = frames[index]
    return SideInputs(x=np.ascontiguousarray(x, dtype=np.float32),
                      y=labels["label"].to_numpy(np.int64)[keep],
                      trial=labels["trial"].to_numpy(str)[keep], block=block[keep],
                      image_index=index[keep])


def side_labels(labels: pd.DataFrame, split: str, side: str) -> pd.DataFrame:
    rows = labels[(labels["split"] == split) & (labels["side"] == side)]
    if rows.empty:
        raise ValueError(f"no {side} samples for split {split!r} in the labels table")
    return rows.reset_index(drop=True)


def train_run(
    spec: RunSpec, images_dir: Path, labels: pd.DataFrame, checkpoint: Path
) -> list[dict[str, Any]]:
    """Train one run on the train side of its split; write its checkpoint; return its curve.

    Validation trials are carved from the training trials; the test side is never loaded.
    The checkpoint's metadata holds the spec, the selected epoch, the validation trials and the
    sample counts. The curve has one record per epoch (losses, validation F1, ``selected``).
    """
    torch.set_num_threads(1)
    # only the train side is read
    frames = read_npz(images_dir / f"{spec.split}.npz", ("train_images",))["train_images"]
    rows = side_labels(labels, spec.split, "train")
    fit_trials, validation_trials = split_validation_trials(
        rows["trial"].unique().tolist(), spec.validation_fraction, spec.seed)
    fit = side_inputs(frames, rows[rows["trial"].isin(fit_trials)], spec.architecture)
    validation = side_inputs(frames, rows[rows["trial"].isin(validation_trials)],
                             spec.architecture)
    n_features, block_size = frames.shape[2], frames.shape[3]
    model = seeded_model(spec.architecture, n_features, block_size, seed=spec.init_seed)
    result = train_classifier(
        model, torch.from_numpy(fit.x), torch.from_numpy(fit.y),
        torch.from_numpy(validation.x), torch.from_numpy(validation.y),
        TrainConfig(learning_rate=spec.learning_rate, epochs=spec.epochs,
                    batch_size=spec.batch_size, seed=spec.init_seed, selection=spec.selection,
                    precision=spec.precision))
    save_checkpoint(checkpoint, result.state_dict, {
        "run": spec.run_id, "architecture": spec.architecture, "n_features": int(n_features),
        "block_size": int(block_size), "selected_epoch": result.selected_epoch,
        "n_fit": len(fit.y), "n_validation": len(validation.y),
        "validation_trials": ",".join(validation_trials),
        "spec": json.dumps(asdict(spec), sort_keys=True)})
    logger.info("%s: kept epoch %d of %d", spec.run_id, result.selected_epoch, spec.epochs)
    return [{**{k: v for k, v in record.items() if k != "seconds"},
             "selected": int(record["epoch"] == result.selected_epoch)}
            for record in result.history]
