"""Outcome labels of the relative blocks (docs/pipeline.md items 4-6).

C = 1 ("motion inhibited", the negative class) when the label feature (the relative
displacement on the task's axis, ``label.feature``) at the last row of the block H ahead is at
most the threshold in magnitude; C = 0 otherwise.
"""

from __future__ import annotations

import numpy as np

from kinodyn.errors import RawDataError
from kinodyn.names.features import FeatureLayout
from kinodyn.pipeline.rules import integer_at_least


def inhibited_blocks(relative: np.ndarray, row: int, threshold: float) -> np.ndarray:
    """``(n,)`` bool: block k is inhibited when ``|feature row|`` at its last row <= threshold.

    ``relative`` is ``(n, M, L)`` relative blocks of one trial; ``row`` the label feature's
    image row (2 for the paper's Δp_z).
    """
    return np.abs(relative[:, -1, row]) <= threshold


def binary_labels(inhibited: np.ndarray, horizon: int) -> np.ndarray:
    """``(n - H,)`` int64: the sample of block k takes the state of block k + H."""
    integer_at_least("horizon", horizon, 1)
    return inhibited[horizon:].astype(np.int64)


def multiclass_labels(inhibited: np.ndarray, horizon: int) -> np.ndarray:
    """``(n - H,)`` int64: the first h in 1..H whose block k + h is inhibited, 0 if none is."""
    integer_at_least("horizon", horizon, 1)
    n_samples = inhibited.shape[0] - horizon
    labels = np.zeros(max(n_samples, 0), dtype=np.int64)
    for h in range(horizon, 0, -1):  # smaller h overwrite: the first inhibited one wins
        ahead = inhibited[h : h + n_samples]
        labels[ahead] = h
    return labels


def check_trial_length(trial_id: str, n_rows: int, block_size: int, horizon: int,
                       layout: FeatureLayout) -> None:
    """Stop unless a trial of ``n_rows`` rows gives one labelled sample: H + 2 blocks of M rows
    (block 0 is dropped, and the sample of block k needs block k + H)."""
    min_rows = (horizon + 2) * block_size
    if n_rows < min_rows:
        raise RawDataError(
            trial_id, layout.sources[0][0],
            f"trial has {n_rows} rows, fewer than the {min_rows} needed for one sample "
            f"(H + 2 = {horizon + 2} blocks of M = {block_size})",
            line=n_rows + 1)
