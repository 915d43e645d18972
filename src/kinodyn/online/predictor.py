"""Per block P(C = 1), predicted class and main feature of a trained run, in batch or streaming.

Both paths share every step: the trial's rows become relative blocks
(:func:`kinodyn.data.blocks.relative_blocks`), are scaled by the run's training scaler and drawn
through its colour table (:func:`kinodyn.data.encoding.encode_images`), and each block (for the
ConvLSTM, the sequence of blocks k-2, k-1, k: docs/pipeline.md item 11) is evaluated alone, as
the robot evaluates it. Batched convolutions round differently from single-block ones (by about
1e-7), so the batch path too evaluates one block at a time: streaming results then equal the
batch results bit for bit. The main feature of a method is the row of its map's maximum
(:func:`kinodyn.evaluation.main_feature`; ``NO_FEATURE`` = -1 where no cell is above 0).

Both paths check the values as ingest does, by its one rule
(:func:`kinodyn.data.plausibility.plausible_limits`) against the run's training rows
(:func:`~kinodyn.data.plausibility.scaler_limits`): an implausible value of a trial folder or
a stream is refused in one line naming its line (and, in a stream, the message's seq and
stamp), not drawn into an image.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from kinodyn.data.bags import read_bag_trial, topic_layout
from kinodyn.data.blocks import relative_blocks
from kinodyn.data.encoding import encode_images
from kinodyn.data.ingest import Trial, read_trial
from kinodyn.data.labels import binary_labels, inhibited_blocks
from kinodyn.data.plausibility import (
    first_implausible,
    implausible_error,
    network_values,
    scaler_limits,
)
from kinodyn.errors import ConfigError, RawDataError
from kinodyn.evaluation import NO_FEATURE, main_feature
from kinodyn.explain.attributions import (
    gradcam_maps,
    gradcam_result,
    integrated_gradients_rows,
    occlusion_rows,
)
from kinodyn.explain.maps import display_maps
from kinodyn.learn.experiment import SEQUENCE_LENGTH
from kinodyn.learn.models import model_input_kind
from kinodyn.learn.sequences import sequence_inputs
from kinodyn.learn.training import predict_logits
from kinodyn.online.run import RunFiles, TrainedRun, load_trained, run_files
from kinodyn.online.stream import CompletedBlock, Row, RowStream

logger = logging.getLogger(__name__)

#: ``(run, inputs (1, ...)) -> maps (1, L, M')`` whose row of the maximum is the main feature,
#: by the method's name in :mod:`kinodyn.names.methods` (``paper``: the paper's Grad-CAM).
#: ``occlusion`` is the drop of the predicted class's logit when a row is replaced by the run's
#: neutral image (:attr:`TrainedRun.neutral`), exact for EventNetC (every kernel is one row
#: high, the classifier linear: :func:`kinodyn.explain.groundtruth.row_occlusion`).
Method = Callable[[TrainedRun, torch.Tensor], np.ndarray]
METHODS: dict[str, Method] = {
    "paper": lambda run, x: gradcam_maps(run.model, x),
    "hirescam": lambda run, x: gradcam_maps(run.model, x, method="hirescam"),
    "integrated_gradients": lambda run, x: integrated_gradients_rows(run.model, x)[:, :, None],
    "occlusion": lambda run, x: occlusion_rows(run.model, x, None, run.neutral)[:, :, None],
}
#: The methods that need the run's neutral image.
NEEDS_NEUTRAL: tuple[str, ...] = ("occlusion",)


@dataclass(frozen=True)
class BlockResult:
    """One block's prediction: ``block`` its relative number, ``first_row`` its first row,
    ``stamp_ns`` its last row's stamp, ``probability`` P(C = 1), ``predicted`` the class,
    ``main_features`` method -> image row (or ``NO_FEATURE``)."""

    block: int
    first_row: int
    stamp_ns: int
    probability: float
    predicted: int
    main_features: dict[str, int]


class Predictor:
    """A trained run applied to trial folders (:meth:`predict_trial`) or rows (:meth:`push`).

    The per-block convolutions are tiny: run torch on one thread (``torch.set_num_threads(1)``,
    as ``kinodyn predict`` does); the predictor leaves torch's settings alone."""

    def __init__(self, trained: TrainedRun, methods: Sequence[str] = ("paper",),
                 trial: str = "stream") -> None:
        unknown = [m for m in methods if m not in METHODS]
        if unknown or not methods:
            raise ConfigError(f"unknown explanation method(s) {unknown}: choose from "
                              f"{', '.join(METHODS)}")
        needing = [m for m in methods if m in NEEDS_NEUTRAL]
        if needing and trained.neutral is None:
            raise ConfigError(
                f"{', '.join(needing)} needs run {trained.run}'s neutral image, the mean of its "
                "training images: name the run by --dataset, --model and --seed in the "
                "pipeline checkout whose encode and label outputs it was trained on")
        self.trained = trained
        self.methods = tuple(methods)
        self.layout = trained.params.dataset.layout
        self.sequence = model_input_kind(trained.architecture) == "sequence"
        self.limits = scaler_limits(trained.scaler.data_min, trained.scaler.data_max,
                                    self.layout, trained.run)
        self.stream = RowStream(self.layout, trained.block_size, trial, self.limits)
        self._frames: deque[np.ndarray] = deque(maxlen=SEQUENCE_LENGTH)

    @classmethod
    def from_run(cls, dataset: str, model: str, seed: int, root: Path = Path("."),
                 methods: Sequence[str] = ("paper",)) -> Predictor:
        """The run ``<model>-s<seed>`` of the pipeline checkout ``root`` (dataset checked)."""
        return cls(load_trained(run_files(root, dataset, model, seed)), methods)

    @classmethod
    def from_files(cls, checkpoint: Path, scalers: Path, params: Path,
                   methods: Sequence[str] = ("paper",)) -> Predictor:
        return cls(load_trained(RunFiles(checkpoint, scalers, params)), methods)

    def images(self, relative: np.ndarray) -> np.ndarray:
        """``(N, M, L)`` relative blocks -> network images ``(N, 3, L, M)`` float32."""
        return encode_images(self.trained.scaler.transform(relative), self.trained.table)

    def evaluate(self, x: torch.Tensor) -> tuple[float, int, dict[str, int]]:
        """P(C = 1), class and main features of ONE input ``(1, 3, L, M)`` or
        ``(1, T, 3, L, M)``. Grad-CAM's own forward pass gives the logits (one forward and
        one backward pass per block)."""
        model, mains = self.trained.model, {}
        if "paper" in self.methods:
            result = gradcam_result(model, x)
            logits = result.logits
            maps = display_maps(result.signed.numpy(), (int(x.shape[-2]), int(x.shape[-1])))
            mains["paper"] = int(main_feature(maps)[0])
        else:
            logits = predict_logits(model, x)
        for name in self.methods:
            if name != "paper":
                mains[name] = int(main_feature(METHODS[name](self.trained, x))[0])
        probability = float(torch.softmax(logits, dim=1)[0, 1])
        return probability, int(logits.argmax(dim=1)[0]), {m: mains[m] for m in self.methods}

    def _inputs(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Model inputs ``(N', ...)`` of a trial's frames ``(N, 3, L, M)`` and their blocks."""
        blocks = np.arange(len(frames))
        if not self.sequence:
            return frames, blocks
        sequences, keep = sequence_inputs(frames, blocks, blocks, SEQUENCE_LENGTH)
        return sequences, blocks[keep]

    def predict_features(self, features: np.ndarray, stamp_ns: np.ndarray) -> list[BlockResult]:
        """Every block of one trial's rows ``(R, L)`` (stamps ``(R,)``), in block order."""
        relative = relative_blocks(features, self.trained.block_size, self.layout.relative_rows)
        x, blocks = self._inputs(self.images(relative))
        m = self.trained.block_size
        results = []
        for index, block in enumerate(blocks.tolist()):
            probability, predicted, mains = self.evaluate(torch.from_numpy(x[index : index + 1]))
            results.append(BlockResult(block, (block + 1) * m, int(stamp_ns[(block + 2) * m - 1]),
                                       probability, predicted, mains))
        return results

    @property
    def rows_needed(self) -> int:
        """Rows before the first result: raw block 0 (it only anchors the positions) and one
        block, or the ConvLSTM's :data:`SEQUENCE_LENGTH` blocks."""
        return (1 + (SEQUENCE_LENGTH if self.sequence else 1)) * self.trained.block_size

    def check_trial(self, trial: Trial) -> None:
        """The error of a trial too short for one result, or of its first implausible value
        (:func:`~kinodyn.data.plausibility.network_values` against :attr:`limits`)."""
        reference = self.layout.sources[0][0]
        if len(trial.seq) < self.rows_needed:
            raise RawDataError(trial.trial_id, reference, self._too_short(len(trial.seq)))
        values = network_values(trial.features, self.layout)
        found = first_implausible(values, self.limits)
        if found is not None:
            row, index = found
            line = int(trial.line_numbers[self.layout.features[index].file][row])
            raise implausible_error(trial.trial_id, self.layout, self.limits, index,
                                    values[row, index], line)

    def _too_short(self, rows: int) -> str:
        return (f"{rows} rows, fewer than the {self.rows_needed} of a first prediction "
                f"(block size {self.trained.block_size}: raw block 0 only anchors the "
                f"positions{', and the ConvLSTM needs 3 blocks' if self.sequence else ''})")

    def predict_trial(self, folder: Path, trial_id: str | None = None) -> tuple[Trial,
                                                                                pd.DataFrame]:
        """Read a raw trial folder (ingest's checks, :meth:`check_trial`) and predict every
        block: the trial and :meth:`table` of the results, with each block's true label where
        the trial shows it."""
        trial = read_trial(folder, trial_id or folder.name, self.layout)
        self.check_trial(trial)
        results = self.predict_features(trial.features, trial.stamp_ns)
        return trial, self.table(results, trial)

    def predict_bag(self, path: Path, trial_id: str, topics: Mapping[str, tuple[str, str]],
                    max_age_s: float, typestore: str) -> tuple[Trial, pd.DataFrame]:
        """Replay a bag offline: its rows, aligned as ingest aligns them
        (:func:`kinodyn.data.bags.read_bag_trial`; ``topics``: feature -> ``(topic, field)``),
        pushed one at a time through the stream (:meth:`push`), as a robot would push them
        live; the trial and :meth:`table` of the results, with the labels it shows."""
        trial, _ = read_bag_trial(path, trial_id, topic_layout(self.layout, topics), max_age_s,
                                  typestore)
        self.reset(trial_id)
        names = self.layout.names
        results = []
        for seq, stamp, values in zip(trial.seq.tolist(), trial.stamp_ns.tolist(),
                                      trial.features.tolist(), strict=True):
            result = self.push({"seq": seq, "stamp_ns": stamp, **dict(zip(names, values,
                                                                         strict=True))})
            if result is not None:
                results.append(result)
        self.reset()
        return trial, self.table(results, trial)

    def push(self, row: Row) -> BlockResult | None:
        """Take one synchronous row; the result of the block it completes, if any.

        A malformed, out-of-order or implausible row, or one that is not a mapping, raises
        ingest's :class:`RawDataError` for it and is dropped; the stream goes on with the next
        row. A row repeating the last accepted one's seq and stamp (a message delivered twice)
        is dropped with a warning (:class:`~kinodyn.online.stream.RowStream`)."""
        completed = self.stream.push(row)
        return None if completed is None else self._stream_result(completed)

    def _stream_result(self, completed: CompletedBlock) -> BlockResult | None:
        self._frames.append(self.images(completed.values[None])[0])
        if self.sequence and len(self._frames) < SEQUENCE_LENGTH:
            return None
        x = np.stack(self._frames)[None] if self.sequence else self._frames[-1][None]
        probability, predicted, mains = self.evaluate(torch.from_numpy(x))
        return BlockResult(completed.block, completed.first_row, completed.stamp_ns,
                           probability, predicted, mains)

    def reset(self, trial: str | None = None) -> None:
        """Start a new trial (named ``trial`` in errors): forget the stream's rows and frames."""
        self.stream.reset(trial)
        self._frames.clear()

    def labels(self, trial: Trial) -> np.ndarray:
        """``(n,)`` true label of each relative block of ``trial`` (-1 for the last H blocks,
        whose future the trial does not show), as the label stage computes it."""
        params, m = self.trained.params, self.trained.block_size
        relative = relative_blocks(trial.features, m, self.layout.relative_rows)
        inhibited = inhibited_blocks(relative, self.layout.row(params.label.feature),
                                     params.label.threshold)
        horizon = params.label.horizon_of(self.trained.split)
        labels = np.full(len(relative), -1, dtype=np.int64)
        labels[: max(len(relative) - horizon, 0)] = binary_labels(inhibited, horizon)
        return labels

    def table(self, results: Sequence[BlockResult], trial: Trial | None = None) -> pd.DataFrame:
        """One row per block: block, first_row, stamp_ns, time_s (from the first result),
        p_inhibited, predicted, ``<method>_row`` and ``<method>`` (the row's name, or
        ``none``), and ``label`` when ``trial`` is given. No result at all is an error: the
        trial or stream was shorter than :attr:`rows_needed`."""
        if not results:
            name, rows = ((trial.trial_id, len(trial.seq)) if trial is not None
                          else (self.stream.trial, self.stream.accepted))
            raise RawDataError(name, self.layout.sources[0][0],
                               f"no block completed: {self._too_short(rows)}")
        names = self.layout.block_names
        frame = pd.DataFrame({
            "block": [r.block for r in results], "first_row": [r.first_row for r in results],
            "stamp_ns": np.array([r.stamp_ns for r in results], dtype=np.int64),
            "p_inhibited": [r.probability for r in results],
            "predicted": [r.predicted for r in results]})
        start = trial.stamp_ns[0] if trial is not None else (results[0].stamp_ns if results
                                                             else 0)
        frame.insert(3, "time_s", (frame["stamp_ns"] - int(start)) / 1e9)
        for method in self.methods:
            rows = [r.main_features[method] for r in results]
            frame[f"{method}_row"] = np.array(rows, dtype=np.int64)
            frame[method] = ["none" if r == NO_FEATURE else names[r] for r in rows]
        if trial is not None:
            frame["label"] = self.labels(trial)[frame["block"].to_numpy()]
        return frame
