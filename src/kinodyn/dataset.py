"""Split-level data path (scale, encode, label) and the one-call loader for notebooks.

The same pure functions back the DVC stages and :func:`load_split`, so what a researcher loads
in a notebook is what the pipeline trains on.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from kinodyn.blocks import BlockSet, trial_blocks
from kinodyn.encoding import ColorTable, color_table, encode_images
from kinodyn.errors import ConfigError
from kinodyn.features import PAPER_FEATURES, FeatureLayout
from kinodyn.ingest import ingest
from kinodyn.labels import binary_labels, inhibited_blocks, multiclass_labels
from kinodyn.scaling import MinMaxScaler, VisualScaler, fit_minmax, fit_visual

SIDES: tuple[str, str] = ("train", "test")
DEFAULT_OBJECTS: tuple[str, ...] = ("zucchini", "potato", "carrot")


def fit_split_scalers(
    rows: pd.DataFrame, train_trials: list[str], block_size: int,
    layout: FeatureLayout = PAPER_FEATURES,
) -> tuple[MinMaxScaler, VisualScaler]:
    """Training and visual scaler fitted on all relative rows of the training trials."""
    blocks = trial_blocks(rows, train_trials, block_size, layout)
    flat = blocks.values.reshape(-1, blocks.values.shape[-1])
    return (fit_minmax(flat, layout.block_names),
            fit_visual(flat, layout.groups, layout.block_names))


def encode_blocks(
    blocks: BlockSet, training_scaler: MinMaxScaler, visual_scaler: VisualScaler,
    table: ColorTable,
) -> dict[str, np.ndarray]:
    """Network images and visual images of every relative block.

    Returns ``images`` and ``visual`` ``(N, 3, L, M)`` float32, ``trial`` ``(N,)`` str and
    ``block`` ``(N,)`` int64.
    """
    return {
        "images": encode_images(training_scaler.transform(blocks.values), table),
        "visual": encode_images(visual_scaler.transform(blocks.values), table),
        "trial": blocks.trial,
        "block": blocks.block,
    }


def label_blocks(
    blocks: BlockSet, horizon: int, feature: str, threshold: float,
    layout: FeatureLayout = PAPER_FEATURES,
) -> pd.DataFrame:
    """One row per labelled sample, in block order: trial, block, image_index, label, multiclass.

    A block is inhibited when ``|feature|`` at its last row is at most ``threshold``
    (``feature`` names a row of ``layout``, e.g. ``p_z``: the relative displacement on z).
    ``image_index`` is the sample's row in the encoded arrays of the same trials; a trial with
    n relative blocks gives n - H samples (k = 0 .. n - H - 1).
    """
    row = layout.row(feature)
    frames = []
    starts = np.flatnonzero(np.r_[True, blocks.trial[1:] != blocks.trial[:-1]])
    ends = np.r_[starts[1:], len(blocks)]
    for start, end in zip(starts, ends, strict=True):
        inhibited = inhibited_blocks(blocks.values[start:end], row, threshold)
        n_samples = end - start - horizon
        frames.append(pd.DataFrame({
            "trial": blocks.trial[start : start + n_samples],
            "block": blocks.block[start : start + n_samples],
            "image_index": np.arange(start, start + n_samples, dtype=np.int64),
            "label": binary_labels(inhibited, horizon),
            "multiclass": multiclass_labels(inhibited, horizon),
        }))
    return pd.concat(frames, ignore_index=True)


@dataclass(frozen=True)
class Samples:
    """Labelled samples of one side of a split.

    ``images`` ``(N, 3, L, M)`` float32 network input, ``visual`` the same drawn with the visual
    scaler; ``labels``/``multiclass`` ``(N,)`` int64; ``trial`` ``(N,)`` str; ``block`` ``(N,)``.
    ``frames`` ``(B, 3, L, M)`` holds every relative block of the side's trials and
    ``image_index`` maps each sample to its row there (to build image sequences).
    """

    images: np.ndarray
    visual: np.ndarray
    labels: np.ndarray
    multiclass: np.ndarray
    trial: np.ndarray
    block: np.ndarray
    frames: np.ndarray
    image_index: np.ndarray

    def __len__(self) -> int:
        return int(self.labels.shape[0])


def make_samples(encoded: dict[str, np.ndarray], labelled: pd.DataFrame) -> Samples:
    index = labelled["image_index"].to_numpy(np.int64)
    return Samples(
        images=encoded["images"][index], visual=encoded["visual"][index],
        labels=labelled["label"].to_numpy(np.int64),
        multiclass=labelled["multiclass"].to_numpy(np.int64),
        trial=labelled["trial"].to_numpy(str), block=labelled["block"].to_numpy(np.int64),
        frames=encoded["images"], image_index=index)


@dataclass(frozen=True)
class SplitData:
    name: str
    train: Samples
    test: Samples
    training_scaler: MinMaxScaler
    visual_scaler: VisualScaler


def load_split(
    raw_dir: str | Path,
    split: str = "random",
    horizon: int = 3,
    block_size: int = 10,
    colormap: str = "seismic",
    feature: str = "p_z",
    threshold: float = 5e-5,
    descriptions: str | Path | None = None,
    objects: tuple[str, ...] = DEFAULT_OBJECTS,
    unknown_object_fold: str = "zucchini",
    layout: FeatureLayout = PAPER_FEATURES,
) -> SplitData:
    """Read the raw trials and return one split's images and labels, as the pipeline makes them.

    ``raw_dir`` is the ``cutting_datasets`` folder; ``descriptions`` defaults to
    ``dataset_descriptions.csv`` beside it. ``split`` is ``random``, ``zucchini_out`` or
    ``loo_<object>``. ``feature`` is the label's feature (``label.feature``); ``layout`` the
    dataset's features (``layout_from_params(params["dataset"]["features"])``).
    """
    raw_dir = Path(raw_dir)
    if descriptions is None:
        descriptions = raw_dir.parent / "dataset_descriptions.csv"
    data = ingest(raw_dir, Path(descriptions), objects, unknown_object_fold, block_size, horizon,
                  layout=layout)
    if split not in data.splits:
        raise ConfigError(f"unknown split {split!r}: one of {', '.join(data.splits)}")
    members = data.splits[split]
    training_scaler, visual_scaler = fit_split_scalers(data.rows, members["train"], block_size,
                                                       layout)
    table = color_table(colormap)
    sides = {}
    for side in SIDES:
        blocks = trial_blocks(data.rows, members[side], block_size, layout)
        encoded = encode_blocks(blocks, training_scaler, visual_scaler, table)
        sides[side] = make_samples(encoded, label_blocks(blocks, horizon, feature, threshold,
                                                         layout))
    return SplitData(split, sides["train"], sides["test"], training_scaler, visual_scaler)
