"""Cutting trials into blocks and making the displacement relative (docs/pipeline.md items 1-3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from kinodyn.names.features import FeatureLayout


def relative_blocks(
    features: np.ndarray, block_size: int, relative_rows: tuple[int, ...]
) -> np.ndarray:
    """Relative blocks of one trial.

    ``features`` is ``(R, L)`` (timesteps x features). The trial is cut into
    ``n = R // block_size`` non-overlapping blocks from row 0, the partial tail dropped. Block 0 is
    dropped; in each block b >= 1 the features of ``relative_rows`` (the positions) are replaced
    by ``p - p(last row of block b-1)``, the others kept. Returns ``(n - 1, block_size, L)``
    float64, relative block k being raw block k + 1.
    """
    if features.ndim != 2:
        raise ValueError(f"features must be (R, L), got shape {features.shape}")
    n_blocks = features.shape[0] // block_size
    blocks = features[: n_blocks * block_size].reshape(n_blocks, block_size, features.shape[1])
    relative = blocks[1:].astype(np.float64, copy=True)
    rows = list(relative_rows)
    relative[:, :, rows] -= blocks[:-1, -1, rows][:, None, :]
    return relative


@dataclass(frozen=True)
class BlockSet:
    """Relative blocks of several trials, in trial order then block order.

    ``values``: ``(N, M, L)`` float64; ``trial``: ``(N,)`` trial ids; ``block``: ``(N,)`` int64
    relative block number within its trial (0 = raw block 1).
    """

    values: np.ndarray
    trial: np.ndarray
    block: np.ndarray

    def __len__(self) -> int:
        return int(self.values.shape[0])


def trial_blocks(
    rows: pd.DataFrame, trials: list[str], block_size: int,
    layout: FeatureLayout,
) -> BlockSet:
    """Relative blocks of ``trials`` (in the given order) from the ingest rows table."""
    grouped = dict(tuple(rows.groupby("trial", sort=False)))
    parts, trial_ids, block_ids = [], [], []
    for trial in trials:
        frame = grouped[trial]
        relative = relative_blocks(frame[list(layout.names)].to_numpy(np.float64), block_size,
                                   layout.relative_rows)
        parts.append(relative)
        trial_ids.append(np.full(len(relative), trial, dtype=object))
        block_ids.append(np.arange(len(relative), dtype=np.int64))
    return BlockSet(
        values=np.concatenate(parts) if parts else np.zeros((0, block_size, len(layout))),
        trial=np.concatenate(trial_ids).astype(str) if trial_ids else np.zeros(0, dtype=str),
        block=np.concatenate(block_ids) if block_ids else np.zeros(0, dtype=np.int64),
    )
