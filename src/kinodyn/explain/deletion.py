"""Faithfulness: the deletion test. Replace each sample's top-ranked feature row by a neutral
row and measure the drop of the predicted class's probability, against a random row.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from kinodyn.explain.attributions import _check_inputs, _check_neutral
from kinodyn.learn.training import predict_logits

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class DeletionResult:
    """Deletion test of one model and one ranking method.

    ``top_drop``: mean over samples of ``p(x) - p(x with its top-ranked row neutral)``, ``p``
    the softmax probability of the class the model predicts for the intact ``x``;
    ``random_drop``: the same for a uniformly random row; ``n`` samples. ``top_rows``,
    ``random_rows`` ``(N,)`` the rows deleted; ``top_drops``, ``random_drops`` ``(N,)`` the
    per-sample drops. A faithful ranking has ``top_drop`` well above ``random_drop``.
    """

    top_drop: float
    random_drop: float
    n: int
    top_rows: np.ndarray
    random_rows: np.ndarray
    top_drops: np.ndarray
    random_drops: np.ndarray


def delete_rows(images: torch.Tensor, rows: np.ndarray, neutral: torch.Tensor) -> torch.Tensor:
    """Copy of ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``) with row ``rows[n]`` of
    sample n replaced, in every channel, column and frame, by that row of ``neutral``
    ``(3, L, M)``."""
    _check_inputs(images)
    reference = _check_neutral(neutral, images)
    chosen = torch.as_tensor(np.asarray(rows), dtype=torch.long)
    n_rows = int(images.shape[-2])
    if chosen.shape != (len(images),) or chosen.min() < 0 or chosen.max() >= n_rows:
        raise ValueError(f"rows must be ({len(images)},) indices in 0 .. {n_rows - 1}")
    selected = torch.arange(n_rows)[None, :] == chosen[:, None]
    mask = selected.reshape(len(images), *([1] * (images.dim() - 3)), n_rows, 1)
    return torch.where(mask, reference.expand_as(images), images)


def deletion_test(
    model: nn.Module,
    images: torch.Tensor,
    ranked_rows: np.ndarray,
    neutral: torch.Tensor,
    seed: int,
) -> DeletionResult:
    """Faithfulness of a row ranking: delete the top row, then a random row, and compare.

    ``images`` ``(N, 3, L, M)`` (or ``(N, T, 3, L, M)``); ``ranked_rows`` ``(N, L)`` row scores
    of any method (top row = argmax, ties to the lowest row); ``neutral`` ``(3, L, M)``; the
    random rows are drawn uniformly from all ``L`` rows (the top row included) by
    ``numpy.random.default_rng(seed)``. See :class:`DeletionResult`.
    """
    _check_inputs(images)
    scores = np.asarray(ranked_rows, dtype=np.float64)
    n, n_rows = len(images), int(images.shape[-2])
    if scores.shape != (n, n_rows):
        raise ValueError(f"ranked_rows must be ({n}, {n_rows}), got {scores.shape}")
    top = scores.argmax(axis=1).astype(np.int64)
    random_rows = np.random.default_rng(seed).integers(0, n_rows, size=n).astype(np.int64)
    logits = predict_logits(model, images)
    predicted = logits.argmax(dim=1, keepdim=True)
    before = torch.softmax(logits.to(torch.float64), dim=1).gather(1, predicted)[:, 0]

    def drop(rows: np.ndarray) -> np.ndarray:
        after_logits = predict_logits(model, delete_rows(images, rows, neutral))
        after = torch.softmax(after_logits.to(torch.float64), dim=1).gather(1, predicted)[:, 0]
        return (before - after).numpy()

    top_drops, random_drops = drop(top), drop(random_rows)
    result = DeletionResult(float(top_drops.mean()), float(random_drops.mean()), n, top,
                            random_rows, top_drops, random_drops)
    logger.info("deletion test: top-row drop %.4f, random-row drop %.4f (n=%d)",
                result.top_drop, result.random_drop, n)
    return result
