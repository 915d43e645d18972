"""Outcomes, F1 scores and Grad-CAM feature utilisation (docs/pipeline.md items 15 and 16).

All functions are pure: arrays and frames in, arrays, numbers and frames out.

Outcome convention (docs/pipeline.md item 15): class 0 ("motion continues") is the positive class,
so TP = predicted 0 and true 0, TN = predicted 1 and true 1, FP = predicted 0 and true 1,
FN = predicted 1 and true 0. The paper's figure captions swap the TP/TN names; reports quote
:data:`OUTCOME_CONVENTION` to say which convention they use.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.spatial.distance import jensenshannon
from sklearn.metrics import f1_score

#: The four outcomes of a binary prediction, in the order every table and figure uses.
OUTCOMES: tuple[str, ...] = ("TP", "TN", "FP", "FN")

#: One sentence a report can quote to state the outcome convention.
OUTCOME_CONVENTION: str = (
    "Class C=0 (motion continues) is the positive class: TP = predicted 0 and true 0, "
    "TN = predicted 1 and true 1, FP = predicted 0 and true 1, FN = predicted 1 and true 0 "
    "(the paper's figure captions swap the TP and TN names)."
)

#: (predicted, true) -> outcome, following OUTCOME_CONVENTION.
_OUTCOME_OF: dict[tuple[int, int], str] = {(0, 0): "TP", (1, 1): "TN", (0, 1): "FP", (1, 0): "FN"}


def _binary_labels(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both label vectors as ``(N,)`` int64, checked to be 1-D, equally long and in {0, 1}."""
    true = np.asarray(y_true)
    pred = np.asarray(y_pred)
    if true.ndim != 1 or pred.ndim != 1 or true.shape != pred.shape:
        raise ValueError(
            f"y_true and y_pred must be 1-D of equal length, got {true.shape} and {pred.shape}"
        )
    for name, values in (("y_true", true), ("y_pred", pred)):
        if not np.isin(values, (0, 1)).all():
            bad = np.unique(values[~np.isin(values, (0, 1))])[:5]
            raise ValueError(f"{name} must hold only the classes 0 and 1, found {bad.tolist()}")
    return true.astype(np.int64), pred.astype(np.int64)


def _check_maps(maps: np.ndarray) -> np.ndarray:
    """``maps`` as ``(N, L, M)`` float64, checked for shape and finiteness."""
    array = np.asarray(maps, dtype=np.float64)
    if array.ndim != 3:
        raise ValueError(f"maps must be (N, L, M), got shape {array.shape}")
    if array.size and not np.isfinite(array).all():
        raise ValueError("maps contain NaN or infinite values")
    return array


def _check_names(maps: np.ndarray, feature_names: Sequence[str]) -> list[str]:
    names = list(feature_names)
    if len(names) != maps.shape[1]:
        raise ValueError(f"{len(names)} feature names for maps with {maps.shape[1]} rows")
    if len(set(names)) != len(names):
        raise ValueError(f"feature names must be distinct, got {names}")
    return names


def outcomes(y_true: np.ndarray, y_pred: np.ndarray) -> np.ndarray:
    """Outcome of each sample.

    ``y_true`` and ``y_pred`` are ``(N,)`` classes in {0, 1}. Returns ``(N,)`` str (``<U2``),
    each one of :data:`OUTCOMES` under :data:`OUTCOME_CONVENTION`.
    """
    true, pred = _binary_labels(y_true, y_pred)
    result = np.empty(true.shape, dtype="<U2")
    for (predicted, actual), name in _OUTCOME_OF.items():
        result[(pred == predicted) & (true == actual)] = name
    return result


def confusion_counts(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, int]:
    """Number of samples of each outcome, keys in :data:`OUTCOMES` order.

    ``y_true`` and ``y_pred`` are ``(N,)`` classes in {0, 1}.
    """
    labels = outcomes(y_true, y_pred)
    return {name: int(np.count_nonzero(labels == name)) for name in OUTCOMES}


def f1_per_class(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[float, float]:
    """F1 score of class 0 and of class 1 (0.0 where a class has no true or predicted sample).

    ``y_true`` and ``y_pred`` are ``(N,)`` classes in {0, 1}.
    """
    true, pred = _binary_labels(y_true, y_pred)
    scores = f1_score(true, pred, labels=[0, 1], average=None, zero_division=0)
    return float(scores[0]), float(scores[1])


#: main_feature of a map with no positive cell: Grad-CAM found no evidence for the class.
NO_FEATURE = -1


def main_feature(maps: np.ndarray) -> np.ndarray:
    """Row (feature) index of each map's maximum, the sample's "main reason".

    ``maps`` is ``(N, L, M)``. Returns ``(N,)`` int64. Ties go to the first maximum in
    row-major order (as :func:`numpy.argmax`), i.e. to the lowest row. A map whose maximum is
    not above 0 (after the ReLU: every weighted activation negative) has no main feature and
    gets :data:`NO_FEATURE`, instead of silently naming row 0. NaN is refused.
    """
    array = _check_maps(maps)
    n, _, m = array.shape
    if m == 0:
        raise ValueError("maps have no columns")
    flat = array.reshape(n, -1)
    main = (flat.argmax(axis=1) // m).astype(np.int64)
    main[flat.max(axis=1) <= 0] = NO_FEATURE
    return main


def empty_map_counts(maps: np.ndarray, y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, int]:
    """Per outcome, the samples whose map has no positive cell (no main feature)."""
    labels = outcomes(y_true, y_pred)
    empty = main_feature(maps) == NO_FEATURE
    return {name: int(np.count_nonzero(empty & (labels == name))) for name in OUTCOMES}


def _outcome_feature_frame(
    hits: np.ndarray, labels: np.ndarray, names: list[str]
) -> tuple[pd.DataFrame, np.ndarray]:
    """Long frame of per-outcome hit counts and the ``(4,)`` sample count of each outcome.

    ``hits`` is ``(N, L)`` bool; ``labels`` ``(N,)`` outcomes.
    """
    counts = np.zeros((len(OUTCOMES), len(names)), dtype=np.int64)
    totals = np.zeros(len(OUTCOMES), dtype=np.int64)
    for row, name in enumerate(OUTCOMES):
        selected = labels == name
        totals[row] = np.count_nonzero(selected)
        counts[row] = hits[selected].sum(axis=0)
    frame = pd.DataFrame(
        {
            "outcome": np.repeat(np.array(OUTCOMES, dtype=object), len(names)),
            "feature": np.tile(np.array(names, dtype=object), len(OUTCOMES)),
            "count": counts.reshape(-1),
        }
    )
    return frame, totals


def feature_utilisation(
    maps: np.ndarray,
    y_true: np.ndarray,
    y_pred: np.ndarray,
    feature_names: Sequence[str],
) -> pd.DataFrame:
    """Share of each outcome's samples whose Grad-CAM maximum lies in each feature row.

    ``maps`` is ``(N, L, M)``; ``y_true``, ``y_pred`` are ``(N,)``; ``feature_names`` has L
    names. Returns a long frame of ``4 * L`` rows, in :data:`OUTCOMES` then feature order, with
    columns ``outcome``, ``feature``, ``count`` (int64: samples of that outcome whose main
    feature is that row) and ``share`` (float64: count / samples of that outcome, 0.0 where the
    outcome has none). Per outcome the counts sum to the outcome's sample count less its
    samples with an empty map (:func:`empty_map_counts`), so shares then sum to less than 1.
    """
    array = _check_maps(maps)
    names = _check_names(array, feature_names)
    labels = outcomes(y_true, y_pred)
    if len(labels) != array.shape[0]:
        raise ValueError(f"{array.shape[0]} maps for {len(labels)} labels")
    main = main_feature(array)
    hits = main[:, None] == np.arange(len(names))[None, :]
    frame, totals = _outcome_feature_frame(hits, labels, names)
    denominator = np.repeat(totals, len(names)).astype(np.float64)
    counts = frame["count"].to_numpy(np.float64)
    frame["share"] = np.divide(
        counts, denominator, out=np.zeros_like(counts), where=denominator > 0
    )
    return frame


def above_threshold_counts(
    maps: np.ndarray,
    y_true: np.ndarray,
    y_pred: np.ndarray,
    threshold: float,
    feature_names: Sequence[str],
) -> pd.DataFrame:
    """Per outcome, the number of samples with any cell of a feature row above ``threshold``.

    ``maps`` is ``(N, L, M)``, expected normalised per sample to [0, 1]; ``y_true``, ``y_pred``
    are ``(N,)``. "Above" is strict: a cell equal to ``threshold`` does not count. A sample can
    count for several features. Returns a long frame of ``4 * L`` rows (OUTCOMES then feature
    order) with columns ``outcome``, ``feature``, ``count`` (int64).
    """
    array = _check_maps(maps)
    names = _check_names(array, feature_names)
    labels = outcomes(y_true, y_pred)
    if len(labels) != array.shape[0]:
        raise ValueError(f"{array.shape[0]} maps for {len(labels)} labels")
    hits = (array > threshold).any(axis=2)
    frame, _ = _outcome_feature_frame(hits, labels, names)
    return frame


def model_agreement(
    predictions: Mapping[str, np.ndarray], main_features: Mapping[str, np.ndarray]
) -> pd.DataFrame:
    """How often each pair of models predicts the same class and names the same main feature.

    ``predictions`` and ``main_features`` map the same model names to ``(N,)`` int arrays over
    the same samples. Returns one row per unordered pair (pairs in the mapping's order, as
    :func:`itertools.combinations`) with columns ``model_a``, ``model_b``,
    ``prediction_agreement`` and ``main_feature_agreement`` (fractions of the N samples).
    """
    if list(predictions) != list(main_features):
        raise ValueError(
            f"predictions and main_features name different models: {list(predictions)} and "
            f"{list(main_features)}"
        )
    arrays = {}
    lengths = set()
    for model in predictions:
        pred = np.asarray(predictions[model])
        main = np.asarray(main_features[model])
        if pred.ndim != 1 or pred.shape != main.shape:
            raise ValueError(
                f"model {model!r}: predictions {pred.shape} and main features {main.shape} "
                "must be 1-D of equal length"
            )
        arrays[model] = (pred, main)
        lengths.add(pred.shape[0])
    if len(lengths) > 1:
        raise ValueError(f"models were evaluated on different sample counts: {sorted(lengths)}")
    if 0 in lengths:
        raise ValueError("no samples to compare")
    rows = []
    for model_a, model_b in itertools.combinations(arrays, 2):
        pred_a, main_a = arrays[model_a]
        pred_b, main_b = arrays[model_b]
        rows.append(
            {
                "model_a": model_a,
                "model_b": model_b,
                "prediction_agreement": float(np.mean(pred_a == pred_b)),
                "main_feature_agreement": float(np.mean(main_a == main_b)),
            }
        )
    columns = ["model_a", "model_b", "prediction_agreement", "main_feature_agreement"]
    return pd.DataFrame(rows, columns=columns)


def _share_table(utilisation: pd.DataFrame) -> pd.DataFrame:
    """``(4, L)`` shares, rows :data:`OUTCOMES`, columns features in the frame's order."""
    missing = {"outcome", "feature", "share"} - set(utilisation.columns)
    if missing:
        raise ValueError(f"utilisation frame lacks columns {sorted(missing)}")
    features = list(dict.fromkeys(utilisation["feature"]))
    table = utilisation.pivot(index="outcome", columns="feature", values="share")
    return table.reindex(index=list(OUTCOMES), columns=features)


def utilisation_distance(util_a: pd.DataFrame, util_b: pd.DataFrame) -> pd.DataFrame:
    """Jensen-Shannon distance (base 2, in [0, 1]) between two models' feature utilisations.

    ``util_a`` and ``util_b`` are frames of :func:`feature_utilisation` over the same features.
    Returns 4 rows (:data:`OUTCOMES` order) with columns ``outcome`` and ``js_distance``: the
    distance between the two share distributions over features for that outcome; NaN where
    either model has no sample of that outcome. 0 means identical, 1 disjoint distributions.
    """
    table_a = _share_table(util_a)
    table_b = _share_table(util_b)
    if list(table_a.columns) != list(table_b.columns):
        raise ValueError(
            f"utilisations cover different features: {list(table_a.columns)} and "
            f"{list(table_b.columns)}"
        )
    values_a = table_a.to_numpy(np.float64)
    values_b = table_b.to_numpy(np.float64)
    if np.isnan(values_a).any() or np.isnan(values_b).any():
        raise ValueError("utilisation frames must hold every outcome x feature pair")
    distances = []
    for row in range(len(OUTCOMES)):
        p, q = values_a[row], values_b[row]
        if p.sum() <= 0 or q.sum() <= 0:
            distances.append(math.nan)
        else:
            distances.append(float(jensenshannon(p, q, base=2)))
    return pd.DataFrame({"outcome": list(OUTCOMES), "js_distance": distances})


def seed_summary(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof=1) of one score over seeds; std 0.0 for one."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"need a non-empty sequence of numbers, got shape {array.shape}")
    std = float(np.std(array, ddof=1)) if array.size > 1 else 0.0
    return float(np.mean(array)), std


def format_mean_std(mean: float, std: float, digits: int = 2) -> str:
    """``"0.85 ± 0.01"``: mean and std with ``digits`` decimals."""
    return f"{mean:.{digits}f} ± {std:.{digits}f}"
