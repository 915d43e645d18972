"""The report's 95 % intervals: the cluster bootstrap of :mod:`kinodyn.report.uncertainty`
applied to Table I's F1, the utilisation shares, the model agreement and the difference
between two models (paired: the same resamples for both)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from kinodyn.evaluation import NO_FEATURE, OUTCOMES, f1_per_class, main_feature
from kinodyn.names.architectures import model_title
from kinodyn.names.features import FeatureLayout
from kinodyn.report.runs import RunResult
from kinodyn.report.uncertainty import (
    Resampling,
    draw_resampling,
    excludes_zero,
    interval,
    ratio_resampled,
    seed_mean_f1,
    trial_confusion,
    trial_index,
)

if TYPE_CHECKING:  # its predictions only; the module needs scikit-learn's ensembles
    from kinodyn.learn.baselines import BaselinePrediction

#: The level of every interval the report prints (its metrics key is ``ci95``).
LEVEL = 0.95

#: Outcome position (OUTCOMES order: TP, TN, FP, FN) of ``predicted * 2 + true``.
_OUTCOME_POSITION = np.array([0, 2, 3, 1])


def resamplings(model_runs: dict[str, list[RunResult]], resamples: int,
                seed: int) -> dict[str, Resampling]:
    """One resampling per split of the test trials (every run's test trials of that split)
    and of its seeds; models of one split share it, so their differences are paired."""
    trials: dict[str, set[str]] = {}
    seeds: dict[str, int] = {}
    for runs in model_runs.values():
        split = runs[0].spec.split
        trials.setdefault(split, set()).update(
            t for r in runs for t in r.sides["test"].trial.tolist())
        seeds[split] = max(seeds.get(split, 0), len(runs))
    return {split: draw_resampling(sorted(trials[split]), seeds[split], resamples, seed, LEVEL)
            for split in sorted(trials)}


def _confusions(runs: list[RunResult], resampling: Resampling) -> np.ndarray:
    """``(S, T, 2, 2)`` per-trial confusion counts of each seed's test side."""
    if len(runs) != resampling.seed_weights.shape[1]:
        raise ValueError(f"{runs[0].spec.model}: {len(runs)} seeds, the split's resampling "
                         f"{resampling.seed_weights.shape[1]}")
    return np.stack([trial_confusion(r.sides["test"].label, r.sides["test"].predicted,
                                     r.sides["test"].trial, resampling.trials) for r in runs])


def f1_resampled(runs: list[RunResult], resampling: Resampling) -> np.ndarray:
    """Seed-mean test F1 of class 0 and 1 in each resample: ``(B, 2)``."""
    return seed_mean_f1(_confusions(runs, resampling), resampling)


def f1_intervals(runs: list[RunResult], resampling: Resampling) -> list[list[float]]:
    """``[[low, high] of F1 C=0, [low, high] of F1 C=1]``."""
    bounds = interval(f1_resampled(runs, resampling), LEVEL)  # (2, 2): (low/high, class)
    return [[float(bounds[0, k]), float(bounds[1, k])] for k in (0, 1)]


def f1_differences(model_runs: dict[str, list[RunResult]], pairs: Sequence[tuple[str, str]],
                   samples: dict[str, Resampling],
                   means: dict[str, tuple[float, float]]) -> list[dict[str, Any]]:
    """Per pair (a, b) of models on one split: seed-mean test F1 of a minus b per class
    (``means``: Table I's seed means), its paired interval, and whether that excludes 0."""
    records = []
    for a, b in pairs:
        split = model_runs[a][0].spec.split
        if model_runs[b][0].spec.split != split:
            continue  # different test trials: no paired difference
        records.append({"models": f"{model_title(a)} − {model_title(b)}",
                        **f1_difference_record(model_runs[a], model_runs[b], samples[split],
                                               means[a], means[b])})
    return records


def f1_difference_record(first: list[RunResult], second: list[RunResult],
                         resampling: Resampling, first_means: Sequence[float],
                         second_means: Sequence[float]) -> dict[str, Any]:
    """``test_f1_0`` and ``test_f1_1``: the seed-mean test F1 of ``first`` minus ``second``
    (their means per class), its paired interval (both on ``resampling``) and whether that
    excludes 0."""
    return difference_record(f1_resampled(first, resampling),
                             f1_resampled(second, resampling),
                             np.subtract(first_means, second_means))


def baseline_resampled(baseline: Sequence[BaselinePrediction],
                       resampling: Resampling) -> np.ndarray:
    """Seed-mean test F1 of class 0 and 1 of a baseline in each resample: ``(B, 2)``.

    ``baseline`` holds one prediction per seed of the split's resampling (a seeded baseline,
    its seeds paired with the models' in order) or one (a baseline without a seed, then the
    same prediction for every seed, through the models' own arithmetic: a model that predicts
    as the baseline differs from it by exactly 0 in every resample)."""
    n_seeds = resampling.seed_weights.shape[1]
    if len(baseline) not in (1, n_seeds):
        raise ValueError(f"{baseline[0].name}: {len(baseline)} seeds, the split's resampling "
                         f"{n_seeds}")
    confusions = np.stack([trial_confusion(b.label, b.predicted, b.trial, resampling.trials)
                           for b in baseline])
    if len(baseline) == 1:
        confusions = np.repeat(confusions, n_seeds, axis=0)
    return seed_mean_f1(confusions, resampling)


def baseline_f1(baseline: Sequence[BaselinePrediction]) -> np.ndarray:
    """The baseline's test F1 of class 0 and 1 per prediction given: ``(S, 2)``."""
    return np.array([f1_per_class(b.label, b.predicted) for b in baseline], dtype=np.float64)


def baseline_difference_record(runs: list[RunResult], baseline: Sequence[BaselinePrediction],
                               resampling: Resampling,
                               means: Sequence[float]) -> dict[str, Any]:
    """As :func:`f1_difference_record` for a model's seeds (``means``: their seed-mean test
    F1) minus a baseline's predictions of the same test samples (:func:`baseline_resampled`:
    one per seed or one for all), paired on ``resampling``."""
    point = np.subtract(means, baseline_f1(baseline).mean(axis=0))
    return difference_record(f1_resampled(runs, resampling),
                             baseline_resampled(baseline, resampling), point)


def difference_record(first: np.ndarray, second: np.ndarray,
                      point: np.ndarray) -> dict[str, Any]:
    """Per class k, ``test_f1_<k>``: the ``difference`` ``point[k]``, the :data:`LEVEL`
    interval of the resampled differences ``first - second`` ``(B, 2)`` and whether it
    excludes 0."""
    bounds = interval(first - second, LEVEL)
    record: dict[str, Any] = {}
    for k in (0, 1):
        low, high = float(bounds[0, k]), float(bounds[1, k])
        record[f"test_f1_{k}"] = {"difference": float(point[k]), "ci95": [low, high],
                                  "excludes_zero": excludes_zero(low, high)}
    return record


def _utilisation_counts(run: RunResult, trials: Sequence[str],
                        n_features: int) -> tuple[np.ndarray, np.ndarray]:
    """Per trial, the samples of each (outcome, main feature) ``(T, 4 * L)`` and of each
    outcome repeated over the features ``(T, 4 * L)``; an empty map counts in its outcome's
    total only (as :func:`~kinodyn.evaluation.feature_utilisation`)."""
    side = run.sides["test"]
    trial = trial_index(side.trial, trials)
    outcome = _OUTCOME_POSITION[np.asarray(side.predicted) * 2 + np.asarray(side.label)]
    main = main_feature(side.maps)
    cells = len(OUTCOMES) * n_features
    has = main != NO_FEATURE
    counts = np.bincount(trial[has] * cells + outcome[has] * n_features + main[has],
                         minlength=len(trials) * cells).reshape(len(trials), cells)
    totals = np.bincount(trial * len(OUTCOMES) + outcome,
                         minlength=len(trials) * len(OUTCOMES)).reshape(len(trials), -1)
    return counts, np.repeat(totals, n_features, axis=1)


def utilisation_intervals(runs: list[RunResult], layout: FeatureLayout,
                          resampling: Resampling) -> dict[str, dict[str, list[float]]]:
    """Per outcome and feature, the interval of the seed-mean test utilisation share."""
    n_features = len(layout)
    pairs = [_utilisation_counts(r, resampling.trials, n_features) for r in runs]
    shares = ratio_resampled(np.stack([c for c, _ in pairs]), np.stack([t for _, t in pairs]),
                             resampling)
    bounds = interval(shares, LEVEL).reshape(2, len(OUTCOMES), n_features)
    return {o: {f: [float(bounds[0, i, j]), float(bounds[1, i, j])]
                for j, f in enumerate(layout.block_names)}
            for i, o in enumerate(OUTCOMES)}


def agreement_intervals(seeds: Sequence[dict[str, RunResult]],
                        pairs: Sequence[tuple[str, str]],
                        resampling: Resampling) -> list[dict[str, Any]]:
    """Per pair of models, the intervals of the seed-mean prediction and main-feature
    agreement: ``seeds`` holds, per seed index, each model's run of that seed (seed i of one
    model against seed i of the other, on the test samples both have); trials and seeds are
    resampled as Table I's (``resampling``, :func:`share_intervals`)."""
    records = []
    for a, b in pairs:
        hits, totals = [], []
        for runs in seeds:
            rows = aligned({m: runs[m] for m in (a, b)})
            side_a, side_b = runs[a].sides["test"], runs[b].sides["test"]
            found, total = trial_counts(
                trial_index(side_a.trial[rows[a]], resampling.trials),
                [side_a.predicted[rows[a]] == side_b.predicted[rows[b]],
                 main_feature(side_a.maps[rows[a]]) == main_feature(side_b.maps[rows[b]])],
                resampling)
            hits.append(found)
            totals.append(total)
        prediction, feature = share_intervals(hits, totals, resampling)
        records.append({"models": f"{model_title(a)} vs {model_title(b)}",
                        "prediction_agreement": prediction, "main_feature_agreement": feature})
    return records


def trial_counts(trial: np.ndarray, hits: Sequence[np.ndarray],
                 resampling: Resampling) -> tuple[np.ndarray, np.ndarray]:
    """Per test trial of ``resampling``: the samples where each of the K conditions ``hits``
    (each ``(N,)`` bool) holds, ``(T, K)``, and all samples, ``(T,)``; ``trial`` ``(N,)`` is
    each sample's trial position (:func:`~kinodyn.report.uncertainty.trial_index`)."""
    n_trials = len(resampling.trials)
    return (np.stack([np.bincount(trial, weights=h.astype(np.float64), minlength=n_trials)
                      for h in hits], axis=1),
            np.bincount(trial, minlength=n_trials))


def seeds_resampling(resampling: Resampling, n_seeds: int) -> Resampling:
    """``resampling`` for statistics of ``n_seeds`` seeds: as it is when it resamples that
    many, else its trials with the seeds held fixed."""
    if n_seeds == resampling.seed_weights.shape[1]:
        return resampling
    return Resampling(resampling.trials, resampling.trial_weights,
                      np.ones((len(resampling.trial_weights), n_seeds), dtype=np.int64),
                      resampling.level)


def share_intervals(hits: Sequence[np.ndarray], totals: Sequence[np.ndarray],
                    resampling: Resampling) -> list[list[float]]:
    """The intervals of K seed-mean shares: per seed, ``hits`` ``(T, K)`` and ``totals``
    ``(T,)`` its counts per test trial of ``resampling`` (:func:`trial_counts`;
    :func:`seeds_resampling` for their number of seeds); one ``[low, high]`` per share."""
    resampling = seeds_resampling(resampling, len(hits))
    shares = ratio_resampled(np.stack(hits), np.stack(totals)[..., None], resampling)
    bounds = interval(shares, LEVEL)
    return [[float(bounds[0, k]), float(bounds[1, k])] for k in range(bounds.shape[1])]


def aligned(runs: dict[str, RunResult], side: str = "test") -> dict[str, np.ndarray]:
    """Row positions of the (trial, block) samples that every run has, in a common order."""
    keys = {name: pd.MultiIndex.from_arrays([r.sides[side].trial, r.sides[side].block])
            for name, r in runs.items()}
    common = None
    for index in keys.values():
        common = index if common is None else common.intersection(index)
    assert common is not None
    common = common.sort_values()
    return {name: index.get_indexer(common) for name, index in keys.items()}


def format_interval(bounds: Sequence[float], digits: int = 2) -> str:
    """``[low, high]`` as the report prints it, e.g. ``[0.78, 0.83]``."""
    return f"[{bounds[0]:.{digits}f}, {bounds[1]:.{digits}f}]"
