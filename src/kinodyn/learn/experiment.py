"""Training the paper's models on the encoded splits (the train stage).

A *run* is one model configuration (``models.<key>`` in params) trained with one seed. Its
inputs come from the encode and label stages' outputs; only the ``train`` side of a split is
read for training and model selection — the test side is read by the gradcam stage alone
(:mod:`kinodyn.explain.maps`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from kinodyn.learn.checkpoints import save_checkpoint
from kinodyn.learn.ensemble import Member, train_ensemble
from kinodyn.learn.identity import ModelIdentity, inputs_sha256
from kinodyn.learn.models import model_input_kind
from kinodyn.learn.sequences import sequence_inputs
from kinodyn.learn.training import (
    TrainConfig,
    TrainResult,
    seeded_model,
    split_validation_trials,
    train_classifier,
)
from kinodyn.names.protocols import carves_validation, loop_selection
from kinodyn.pipeline.artifacts import read_npz
from kinodyn.pipeline.params import Params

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
    #: the image rows it is trained on, in order (``dataset.features``' names)
    features: tuple[str, ...] = ()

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


def identity_of(spec: RunSpec, block_size: int, inputs: str | None) -> ModelIdentity:
    """The identity of run ``spec`` trained on images of ``block_size`` columns and the
    training inputs of digest ``inputs`` (:mod:`kinodyn.learn.identity`)."""
    return ModelIdentity(run=spec.run_id, seed=spec.seed, architecture=spec.architecture,
                         features=tuple(spec.features), block_size=block_size,
                         spec=json.loads(json.dumps(dataclasses.asdict(spec))),
                         inputs_sha256=inputs)


def run_specs(params: Params) -> list[RunSpec]:
    """Every (model, seed) of params' ``models`` and ``train.seeds``, in a fixed order."""
    train, models = params.train, params.models
    assert train is not None and models is not None  # a stage that trains reads both
    return [
        RunSpec(model=key, seed=seed, architecture=config.architecture, split=config.split,
                learning_rate=config.learning_rate, epochs=config.epochs,
                batch_size=train.batch_size, selection=train.selection,
                validation_fraction=train.validation_fraction, precision=config.precision,
                features=params.dataset.layout.names)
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


@dataclass(frozen=True)
class PreparedRun:
    """A run's fit and validation inputs, its seeded initial model and its training config."""

    spec: RunSpec
    fit: SideInputs
    validation: SideInputs
    validation_trials: list[str]
    n_features: int
    block_size: int
    model: torch.nn.Module
    config: TrainConfig
    inputs_sha256: str  # of its split's images and the labels (kinodyn.learn.identity)


def prepare_run(spec: RunSpec, images_dir: Path, labels: pd.DataFrame) -> PreparedRun:
    """Read the train side of a run's split, carve its validation trials, seed its model.

    Validation trials are carved from the training trials and the test side is never loaded,
    except under the authors' protocol (``selection: test``), which trains on every training
    trial and validates on the test side (:mod:`kinodyn.names.protocols`).
    """
    keys = ("train_images",) if carves_validation(spec.selection) else ("train_images",
                                                                           "test_images")
    arrays = read_npz(images_dir / f"{spec.split}.npz", keys)
    frames = arrays["train_images"]
    fit, validation, validation_trials = protocol_sides(spec, arrays, labels)
    n_features, block_size = int(frames.shape[2]), int(frames.shape[3])
    model = seeded_model(spec.architecture, n_features, block_size, seed=spec.init_seed)
    config = TrainConfig(learning_rate=spec.learning_rate, epochs=spec.epochs,
                         batch_size=spec.batch_size, seed=spec.init_seed,
                         selection=loop_selection(spec.selection), precision=spec.precision)
    return PreparedRun(spec, fit, validation, validation_trials, n_features, block_size, model,
                       config, inputs_sha256(images_dir / f"{spec.split}.npz", labels))


def protocol_sides(spec: RunSpec, encoded: Mapping[str, np.ndarray], labels: pd.DataFrame,
                   ) -> tuple[SideInputs, SideInputs, list[str]]:
    """(fit, validation, validation trials) of ``spec``'s protocol from the split's
    ``train_images`` (and ``test_images`` for the authors' protocol) ``(N, 3, L, M)``: the
    training trials less the seeded validation trials, or, under ``selection: test``, every
    training trial with the test side as validation (no validation trials)."""
    rows = side_labels(labels, spec.split, "train")
    frames = encoded["train_images"]
    if not carves_validation(spec.selection):
        test = side_inputs(encoded["test_images"], side_labels(labels, spec.split, "test"),
                           spec.architecture)
        return side_inputs(frames, rows, spec.architecture), test, []
    fit_trials, validation_trials = split_validation_trials(
        rows["trial"].unique().tolist(), spec.validation_fraction, spec.seed)
    fit = side_inputs(frames, rows[rows["trial"].isin(fit_trials)], spec.architecture)
    validation = side_inputs(frames, rows[rows["trial"].isin(validation_trials)],
                             spec.architecture)
    return fit, validation, validation_trials


def every_training_sample(fit: SideInputs, validation: SideInputs) -> SideInputs:
    """The fit samples then the validation samples: what a refit trains on."""
    return SideInputs(*(np.concatenate([getattr(fit, name), getattr(validation, name)])
                        for name in ("x", "y", "trial", "block", "image_index")))


def refit_inputs(run: PreparedRun, epochs: int) -> PreparedRun:
    """The second training of ``selection: refit``: every training trial (the fit and the
    validation trials), the run's own initial weights again, ``epochs`` epochs, the last kept;
    no validation data."""
    spec = run.spec
    every = every_training_sample(run.fit, run.validation)
    model = seeded_model(spec.architecture, run.n_features, run.block_size, seed=spec.init_seed)
    config = dataclasses.replace(run.config, epochs=epochs, selection="last")
    return PreparedRun(spec, every, run.validation, run.validation_trials, run.n_features,
                       run.block_size, model, config, run.inputs_sha256)


def train_prepared(runs: list[PreparedRun], *, refit: bool) -> list[TrainResult]:
    """Train ``runs`` (one vectorised ensemble when there are several, else the one-model
    loop); a refit's second training has no validation data."""
    names = [run.spec.run_id + (" (refit)" if refit else "") for run in runs]
    if len(runs) == 1:
        run = runs[0]
        validation = (None, None) if refit else (torch.from_numpy(run.validation.x),
                                                 torch.from_numpy(run.validation.y))
        return [train_classifier(run.model, torch.from_numpy(run.fit.x),
                                 torch.from_numpy(run.fit.y), *validation, run.config,
                                 name=names[0])]
    return train_ensemble([
        Member(run.model, torch.from_numpy(run.fit.x), torch.from_numpy(run.fit.y),
               None if refit else torch.from_numpy(run.validation.x),
               None if refit else torch.from_numpy(run.validation.y), run.config)
        for run in runs], names)


def train_with_protocol(runs: list[PreparedRun]) -> tuple[list[PreparedRun], list[TrainResult]]:
    """Train ``runs`` under their ``selection`` protocol; for ``refit`` the kept models are the
    second training's, their curves and chosen epochs the first's. Returns the runs as the
    kept models were trained (a refit's inputs: every training trial) and their results."""
    first = train_prepared(runs, refit=False)
    if runs[0].spec.selection != "refit":
        return runs, first
    return train_refit(runs, first)


def train_refit(runs: list[PreparedRun], first: list[TrainResult]
                ) -> tuple[list[PreparedRun], list[TrainResult]]:
    """``selection: refit``'s second training of ``runs`` after their ``first``: every training
    trial, each run's own initial weights, its chosen number of epochs. Returns the runs as the
    kept models were trained and their results (the second's weights, the first's curve and
    chosen epoch)."""
    again = [refit_inputs(run, result.selected_epoch) for run, result in zip(runs, first,
                                                                             strict=True)]
    second = train_prepared(again, refit=True)
    logger.info("refit on every training trial: %s", ", ".join(
        f"{run.spec.run_id} {result.selected_epoch} epochs" for run, result in zip(
            runs, first, strict=True)))
    return again, [TrainResult(b.state_dict, a.history, a.selected_epoch)
                   for a, b in zip(first, second, strict=True)]


def finish_run(run: PreparedRun, result: TrainResult, checkpoint: Path) -> list[dict[str, Any]]:
    """Write a run's checkpoint and return its curve.

    The checkpoint's metadata holds what the run was trained for
    (:class:`~kinodyn.learn.identity.ModelIdentity`: run, seed, architecture, features, block
    size, spec, the digests of its params and training inputs), the selected epoch, the
    validation trials and the sample counts. The curve has one record per epoch (losses,
    validation F1, ``selected``).
    """
    spec = run.spec
    identity = identity_of(spec, run.block_size, run.inputs_sha256)
    if len(spec.features) != run.n_features:
        raise ValueError(f"{spec.run_id}: {run.n_features} image rows, but the spec names "
                         f"{len(spec.features)} features ({', '.join(spec.features)})")
    save_checkpoint(checkpoint, result.state_dict, {
        **identity.metadata(), "n_features": run.n_features,
        "selected_epoch": result.selected_epoch,
        "n_fit": len(run.fit.y), "n_validation": len(run.validation.y),
        "validation_trials": ",".join(run.validation_trials)})
    logger.info("%s: kept epoch %d of %d", spec.run_id, result.selected_epoch, spec.epochs)
    return [{**{k: v for k, v in record.items() if k != "seconds"},
             "selected": int(record["epoch"] == result.selected_epoch)}
            for record in result.history]


def train_run(
    spec: RunSpec, images_dir: Path, labels: pd.DataFrame, checkpoint: Path
) -> list[dict[str, Any]]:
    """Train one run alone on the train side of its split; write its checkpoint; return its
    curve (:func:`prepare_run`, :func:`finish_run`)."""
    torch.set_num_threads(1)
    (run,), (result,) = train_with_protocol([prepare_run(spec, images_dir, labels)])
    return finish_run(run, result, checkpoint)


#: Architectures trained as vectorised ensembles (:mod:`kinodyn.learn.ensemble_forward` has
#: their batched forward pass). A batched ConvLSTM was exact but slower on one CPU thread than
#: its own one-model loop (docs/performance.md), so its runs train one by one.
VECTORISED: frozenset[str] = frozenset({"eventnet_c"})


def trains_one_by_one(specs: list[RunSpec]) -> bool:
    """Whether :func:`train_ensemble_runs` trains ``specs`` with the one-model loop, run by run:
    a single run (the loop is faster) or a non-:data:`VECTORISED` architecture."""
    return len(specs) == 1 or specs[0].architecture not in VECTORISED


def ensemble_key(spec: RunSpec) -> tuple[str, int, int, str]:
    """Runs with equal keys can train as one ensemble (:mod:`kinodyn.learn.ensemble`): the same
    architecture, epochs, batch size and precision; data, learning rate and seed may differ."""
    return (spec.architecture, spec.epochs, spec.batch_size, spec.precision)


def ensembles(specs: list[RunSpec], workers: int) -> list[list[RunSpec]]:
    """The train stage's jobs: runs of a :data:`VECTORISED` architecture grouped by
    :func:`ensemble_key` (first appearance order), every other run alone. Where there are fewer
    jobs than ``workers``, each group is cut into ``ceil(workers / n_jobs)`` consecutive chunks
    of near-equal size, so that every process has an ensemble."""
    groups: dict[tuple[str, int, int, str] | int, list[RunSpec]] = {}
    for position, spec in enumerate(specs):
        key = ensemble_key(spec) if spec.architecture in VECTORISED else position
        groups.setdefault(key, []).append(spec)
    pieces = max(1, math.ceil(workers / len(groups))) if groups else 1
    chunks = []
    for group in groups.values():
        size = math.ceil(len(group) / min(pieces, len(group)))
        chunks += [group[start : start + size] for start in range(0, len(group), size)]
    return chunks


def train_ensemble_runs(
    specs: list[RunSpec], images_dir: Path, labels: pd.DataFrame, checkpoints: list[Path]
) -> list[list[dict[str, Any]]]:
    """Train runs of one :func:`ensemble_key` together, one step updating all of them; write
    each run's checkpoint (the layout :func:`train_run` writes) and return each run's curve.

    Every member has its run's own initial weights, batch order, validation trials and epoch
    selection; only the float rounding differs from :func:`train_run`.
    """
    torch.set_num_threads(1)
    if len({ensemble_key(spec) for spec in specs}) != 1:
        raise ValueError("an ensemble's runs must share architecture, epochs, batch size and "
                         "precision")
    if trains_one_by_one(specs):
        return [train_run(spec, images_dir, labels, checkpoint)
                for spec, checkpoint in zip(specs, checkpoints, strict=True)]
    runs, results = train_with_protocol([prepare_run(spec, images_dir, labels)
                                         for spec in specs])
    return [finish_run(run, result, checkpoint)
            for run, result, checkpoint in zip(runs, results, checkpoints, strict=True)]
