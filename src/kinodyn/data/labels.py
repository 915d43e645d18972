"""Outcome labels of the relative blocks (docs/pipeline.md items 4-6).

C = 1 ("motion inhibited", the negative class) when the label feature (the relative
displacement on the task's axis, ``label.feature``) at the last row of the block H ahead is at
most the threshold in magnitude; C = 0 otherwise.
"""

from __future__ import annotations

import numpy as np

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
