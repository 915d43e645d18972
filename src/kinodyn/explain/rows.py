"""Row-level views of explanations: a map's per-feature-row score, and how two explanations
agree (per-sample Spearman rank correlation, top-row agreement, top-row shares).

A *feature row* is image row ``i`` across all 3 colour channels and all ``M`` columns (and all
``T`` frames of a sequence model).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import rankdata

from kinodyn.evaluation import NO_FEATURE


def row_scores(maps: np.ndarray) -> np.ndarray:
    """Score of each feature row: the maximum of the map over the row's ``M`` columns.

    ``maps`` ``(N, L, M)`` (display maps, non-negative). Returns ``(N, L)`` float64. The maximum
    (not the sum) is used so that the top-scoring row is exactly
    :func:`kinodyn.evaluation.main_feature`, the paper's "main feature" (the row holding the
    map's maximum; ties to the lowest row in both).
    """
    array = np.asarray(maps, dtype=np.float64)
    if array.ndim != 3 or array.shape[2] == 0:
        raise ValueError(f"maps must be (N, L, M) with M >= 1, got shape {array.shape}")
    if array.size and not np.isfinite(array).all():
        raise ValueError("maps contain NaN or infinite values")
    return array.max(axis=2)


def _check_rows(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    first = np.asarray(a, dtype=np.float64)
    second = np.asarray(b, dtype=np.float64)
    if first.ndim != 2 or first.shape != second.shape:
        raise ValueError(
            f"row scores must be two (N, L) arrays of equal shape, got {first.shape} and "
            f"{second.shape}"
        )
    if first.size and not (np.isfinite(first).all() and np.isfinite(second).all()):
        raise ValueError("row scores contain NaN or infinite values")
    return first, second


def rank_correlation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Spearman rank correlation of each sample's row scores.

    ``a``, ``b`` ``(N, L)``. Ranks are taken per sample (ties get their average rank, as
    :func:`scipy.stats.spearmanr`), then the Pearson correlation of the ranks. Returns ``(N,)``
    float64 in [-1, 1]; NaN where either sample's scores are constant (no ranking to compare).
    Summarise with :func:`nan_mean`.
    """
    first, second = _check_rows(a, b)
    if first.shape[0] == 0:
        return np.empty(0, dtype=np.float64)
    ranks_a = rankdata(first, axis=1)
    ranks_b = rankdata(second, axis=1)
    ranks_a -= ranks_a.mean(axis=1, keepdims=True)
    ranks_b -= ranks_b.mean(axis=1, keepdims=True)
    covariance = (ranks_a * ranks_b).sum(axis=1)
    spread = np.sqrt((ranks_a**2).sum(axis=1) * (ranks_b**2).sum(axis=1))
    result = np.full(first.shape[0], np.nan)
    defined = spread > 0
    result[defined] = np.clip(covariance[defined] / spread[defined], -1.0, 1.0)
    return result


def nan_mean(values: np.ndarray) -> tuple[float, int]:
    """``(mean of the finite values, number of NaN values)`` of a 1-D array; the mean is NaN
    when no value is finite."""
    array = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(array)
    mean = float(array[finite].mean()) if finite.any() else float("nan")
    return mean, int(np.count_nonzero(~finite))


def top_feature_agreement(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of samples whose top-scoring row (argmax, ties to the lowest row) agrees.

    ``a``, ``b`` ``(N, L)`` row scores, N >= 1.
    """
    first, second = _check_rows(a, b)
    if first.shape[0] == 0:
        raise ValueError("no samples to compare")
    return float(np.mean(first.argmax(axis=1) == second.argmax(axis=1)))


def top_feature_shares(top: np.ndarray, n_features: int) -> np.ndarray:
    """Share of samples whose top row is each feature: ``(L,)`` float64.

    ``top`` ``(N,)`` row indices (e.g. :func:`kinodyn.evaluation.main_feature` of the maps);
    :data:`kinodyn.evaluation.NO_FEATURE` (an empty map) counts in N but for no row, so the
    shares sum to 1 less the share of empty maps.
    """
    rows = np.asarray(top, dtype=np.int64)
    if rows.ndim != 1 or rows.size == 0:
        raise ValueError(f"top must be a non-empty (N,) array, got shape {rows.shape}")
    if rows.min() < NO_FEATURE or rows.max() >= n_features:
        raise ValueError(f"top rows must lie in 0 .. {n_features - 1} (or be NO_FEATURE)")
    return np.bincount(rows[rows != NO_FEATURE], minlength=n_features) / rows.size


def compare_methods(gradcam_rows: np.ndarray, other_rows: np.ndarray) -> dict[str, float]:
    """Agreement of two attribution methods on the same samples.

    ``gradcam_rows``, ``other_rows`` ``(N, L)`` row scores (e.g. :func:`row_scores` of Grad-CAM
    maps and :func:`integrated_gradients_rows`). Returns ``top_feature_agreement`` (fraction),
    ``mean_spearman`` (nan-mean of :func:`rank_correlation`) and ``n_undefined`` (samples whose
    correlation is NaN, as a float).
    """
    mean, undefined = nan_mean(rank_correlation(gradcam_rows, other_rows))
    return {
        "top_feature_agreement": top_feature_agreement(gradcam_rows, other_rows),
        "mean_spearman": mean,
        "n_undefined": float(undefined),
    }
