"""Trial-level uncertainty: a cluster bootstrap over whole test trials, and over the seeds.

The samples of one trial are consecutive blocks of one motion and strongly correlated, and a
test side holds few trials, so the unit that would change on other data is the trial, not the
sample. Each resample draws the test trials with replacement (a trial drawn twice counts
twice) and, independently, the seeds with replacement; a statistic is recomputed from the
per-trial counts with those weights, so 2,000 resamples are a few matrix products.

Two models compared on the same split use the same resamples (a *paired* bootstrap): the
interval of their difference then holds only what differs between them, and two models with
identical predictions get exactly [0, 0]. Intervals are percentile intervals (numpy's linear
quantile) at ``level``. Everything is seeded by ``aggregate.bootstrap.seed``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Resampling:
    """The resamples of one split's test side.

    ``trials`` ``(T,)`` the test trials in sorted order; ``trial_weights`` ``(B, T)`` how often
    each trial is drawn in resample b (each row sums to T); ``seed_weights`` ``(B, S)`` the
    same for the seeds (each row sums to S).
    """

    trials: tuple[str, ...]
    trial_weights: np.ndarray
    seed_weights: np.ndarray
    level: float


def draw_resampling(trials: Sequence[str], n_seeds: int, resamples: int, seed: int,
                    level: float) -> Resampling:
    """``resamples`` cluster-bootstrap draws of the distinct ``trials`` and of ``n_seeds``
    seeds, from ``numpy.random.default_rng(seed)`` (trials first, then seeds)."""
    names = tuple(sorted(set(trials)))
    if not names or n_seeds < 1 or resamples < 1:
        raise ValueError(f"nothing to resample: {len(names)} trials, {n_seeds} seeds, "
                         f"{resamples} resamples")
    rng = np.random.default_rng(seed)
    trial_weights = rng.multinomial(len(names), np.full(len(names), 1 / len(names)),
                                    size=resamples)
    seed_weights = rng.multinomial(n_seeds, np.full(n_seeds, 1 / n_seeds), size=resamples)
    return Resampling(names, trial_weights, seed_weights, level)


def trial_index(trial: np.ndarray, trials: Sequence[str]) -> np.ndarray:
    """Position of each sample's trial in ``trials`` ``(N,)``; every trial must be there."""
    positions = {name: i for i, name in enumerate(trials)}
    try:
        return np.fromiter((positions[t] for t in trial.tolist()), dtype=np.int64,
                           count=len(trial))
    except KeyError as error:
        raise ValueError(f"sample of trial {error.args[0]!r}, not among the resampled "
                         "trials") from None


def trial_confusion(label: np.ndarray, predicted: np.ndarray, trial: np.ndarray,
                    trials: Sequence[str]) -> np.ndarray:
    """Confusion counts per trial: ``(T, 2, 2)``, ``[t, y, y_hat]`` = samples of trial t with
    true class y predicted as y_hat (classes in {0, 1})."""
    index = trial_index(trial, trials) * 4 + np.asarray(label) * 2 + np.asarray(predicted)
    return np.bincount(index, minlength=4 * len(trials)).reshape(len(trials), 2, 2)


def f1_from_confusion(confusion: np.ndarray) -> np.ndarray:
    """F1 of class 0 and class 1 from confusion counts ``(..., 2, 2)`` -> ``(..., 2)``; 0.0
    where a class has no true and no predicted sample (as :func:`~kinodyn.evaluation.
    f1_per_class`)."""
    confusion = np.asarray(confusion, dtype=np.float64)
    hits = np.diagonal(confusion, axis1=-2, axis2=-1)
    denominator = confusion.sum(-1) + confusion.sum(-2)  # true + predicted of each class
    return np.divide(2 * hits, denominator, out=np.zeros_like(hits), where=denominator > 0)


def seed_mean_f1(confusions: np.ndarray, resampling: Resampling) -> np.ndarray:
    """Per resample, the seed-mean F1 of each class: ``confusions`` ``(S, T, 2, 2)`` (one
    :func:`trial_confusion` per seed) -> ``(B, 2)``."""
    per_seed = np.einsum("bt,styz->bsyz", resampling.trial_weights, confusions)
    f1 = f1_from_confusion(per_seed)  # (B, S, 2)
    n_seeds = confusions.shape[0]
    return np.einsum("bs,bsk->bk", resampling.seed_weights, f1) / n_seeds


def ratio_resampled(numerator: np.ndarray, denominator: np.ndarray,
                    resampling: Resampling) -> np.ndarray:
    """Per resample, the seed mean of sum(numerator) / sum(denominator) over the drawn trials:
    ``numerator`` ``(S, T, K)``, ``denominator`` ``(S, T, K)`` or ``(S, T, 1)`` -> ``(B, K)``,
    0.0 where the drawn trials have no denominator (a share of an outcome that never occurs)."""
    top = np.einsum("bt,stk->bsk", resampling.trial_weights, numerator.astype(np.float64))
    bottom = np.einsum("bt,stk->bsk", resampling.trial_weights, denominator.astype(np.float64))
    bottom = np.broadcast_to(bottom, top.shape)
    share = np.divide(top, bottom, out=np.zeros_like(top), where=bottom > 0)
    return np.einsum("bs,bsk->bk", resampling.seed_weights, share) / numerator.shape[0]


def interval(values: np.ndarray, level: float) -> np.ndarray:
    """Percentile interval of resampled ``values`` ``(B, ...)`` -> ``(2, ...)`` (low, high)."""
    tail = (1 - level) / 2
    return np.quantile(values, [tail, 1 - tail], axis=0)


def excludes_zero(low: float, high: float) -> bool:
    """Whether the interval [low, high] of a difference lies wholly on one side of 0."""
    return low > 0 or high < 0
