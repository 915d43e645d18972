"""Split-level data path of stages scale, encode and label.

The same pure functions back the DVC stages and the notebook loader
(:func:`kinodyn.data.loader.load_split`), so what a researcher loads in a notebook is what the
pipeline trains on.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from kinodyn.data.blocks import BlockSet, trial_blocks
from kinodyn.data.encoding import ColorTable, encode_images
from kinodyn.data.labels import binary_labels, inhibited_blocks, multiclass_labels
from kinodyn.data.scaling import MinMaxScaler, VisualScaler, fit_minmax, fit_visual
from kinodyn.names.features import FeatureLayout

SIDES: tuple[str, str] = ("train", "test")


def side_blocks(rows: pd.DataFrame, members: dict[str, list[str]], block_size: int,
                layout: FeatureLayout) -> dict[str, BlockSet]:
    """The relative blocks of each side (``train``, ``test``) of one split, whose trial ids per
    side are ``members`` (an entry of splits.json)."""
    return {side: trial_blocks(rows, members[side], block_size, layout) for side in SIDES}


def fit_split_scalers(
    rows: pd.DataFrame, train_trials: list[str], block_size: int,
    layout: FeatureLayout,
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
    layout: FeatureLayout,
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
