"""Outcomes, F1, feature utilisation and model comparison on hand-made examples."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from kinodyn.evaluation import (
    OUTCOME_CONVENTION,
    OUTCOMES,
    above_threshold_counts,
    confusion_counts,
    f1_per_class,
    feature_utilisation,
    format_mean_std,
    main_feature,
    model_agreement,
    outcomes,
    seed_summary,
    utilisation_distance,
)

# 8 samples covering all four outcomes (class 0 is positive, docs/pipeline.md item 15):
#   (pred, true): (0,0) TP, (0,0) TP, (1,0) FN, (1,1) TN, (1,1) TN, (0,1) FP, (1,0) FN, (1,1) TN
Y_TRUE = np.array([0, 0, 0, 1, 1, 1, 0, 1])
Y_PRED = np.array([0, 0, 1, 1, 1, 0, 1, 1])


def test_outcomes_follow_reference_convention() -> None:
    assert OUTCOMES == ("TP", "TN", "FP", "FN")
    assert outcomes(Y_TRUE, Y_PRED).tolist() == ["TP", "TP", "FN", "TN", "TN", "FP", "FN", "TN"]
    assert "TP = predicted 0 and true 0" in OUTCOME_CONVENTION


def test_confusion_counts() -> None:
    counts = confusion_counts(Y_TRUE, Y_PRED)
    assert counts == {"TP": 2, "TN": 3, "FP": 1, "FN": 2}
    assert list(counts) == list(OUTCOMES)


def test_outcomes_refuse_bad_labels() -> None:
    with pytest.raises(ValueError, match="only the classes 0 and 1"):
        outcomes(np.array([0, 2]), np.array([0, 1]))
    with pytest.raises(ValueError, match="equal length"):
        outcomes(np.array([0, 1, 1]), np.array([0, 1]))


def test_f1_per_class_by_hand() -> None:
    # Class 0: TP=2, FP=1, FN=2 -> F1 = 2*2 / (2*2 + 1 + 2) = 4/7.
    # Class 1: its own TP = TN = 3, its FP = our FN = 2, its FN = our FP = 1 -> 6 / 9 = 2/3.
    f1_0, f1_1 = f1_per_class(Y_TRUE, Y_PRED)
    assert f1_0 == pytest.approx(4 / 7)
    assert f1_1 == pytest.approx(2 / 3)


def test_f1_per_class_zero_division_is_zero() -> None:
    # Class 1 never occurs nor is predicted: its F1 is 0.0, class 0 is perfect.
    assert f1_per_class(np.array([0, 0]), np.array([0, 0])) == (1.0, 0.0)


def test_main_feature_tie_goes_to_first_in_row_major_order() -> None:
    maps = np.zeros((2, 3, 4))
    maps[0, 2, 0] = 1.0  # flat index 8
    maps[0, 1, 3] = 1.0  # flat index 7: first in row-major order (column-major would pick row 2)
    maps[1, 2, 1] = 0.9
    maps[1, 0, 3] = 0.5
    assert main_feature(maps).tolist() == [1, 2]


def test_main_feature_refuses_nan() -> None:
    with pytest.raises(ValueError, match="NaN"):
        main_feature(np.full((1, 2, 2), np.nan))


def _four_maps() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """4 maps of 3 features x 2 steps: outcomes TP, TP, TN, FP and no FN."""
    maps = np.array(
        [
            [[0.1, 0.2], [0.3, 1.0], [0.0, 0.5]],  # max in row 1 (b)
            [[0.1, 0.2], [0.3, 0.4], [1.0, 0.5]],  # max in row 2 (c)
            [[0.0, 0.0], [1.0, 0.0], [0.0, 0.2]],  # max in row 1 (b)
            [[0.0, 0.9], [0.1, 0.0], [0.9, 0.0]],  # tie rows 0 and 2 -> row 0 (a)
        ]
    )
    y_true = np.array([0, 0, 1, 1])
    y_pred = np.array([0, 0, 1, 0])
    return maps, y_true, y_pred


def test_feature_utilisation_exact_shares() -> None:
    maps, y_true, y_pred = _four_maps()
    frame = feature_utilisation(maps, y_true, y_pred, ["a", "b", "c"])
    assert list(frame.columns) == ["outcome", "feature", "count", "share"]
    assert frame["outcome"].tolist() == ["TP"] * 3 + ["TN"] * 3 + ["FP"] * 3 + ["FN"] * 3
    assert frame["feature"].tolist() == ["a", "b", "c"] * 4
    assert frame["count"].tolist() == [0, 1, 1, 0, 1, 0, 1, 0, 0, 0, 0, 0]
    # FN has no sample: its shares are 0, not NaN.
    assert frame["share"].tolist() == [0.0, 0.5, 0.5, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def test_feature_utilisation_refuses_wrong_names() -> None:
    maps, y_true, y_pred = _four_maps()
    with pytest.raises(ValueError, match="2 feature names"):
        feature_utilisation(maps, y_true, y_pred, ["a", "b"])


def test_above_threshold_is_strict() -> None:
    maps = np.array(
        [
            [[0.7, 0.1], [0.71, 0.0]],  # TP: row 0 equals the threshold (not counted), row 1 above
            [[0.8, 0.9], [0.7, 0.7]],  # TP: row 0 above, row 1 only equal
            [[1.0, 0.0], [0.0, 1.0]],  # FN: both rows above
        ]
    )
    frame = above_threshold_counts(
        maps, np.array([0, 0, 0]), np.array([0, 0, 1]), 0.7, ["a", "b"]
    )
    assert list(frame.columns) == ["outcome", "feature", "count"]
    counts = {(o, f): c for o, f, c in frame.itertuples(index=False, name=None)}
    assert counts == {
        ("TP", "a"): 1, ("TP", "b"): 1,
        ("TN", "a"): 0, ("TN", "b"): 0,
        ("FP", "a"): 0, ("FP", "b"): 0,
        ("FN", "a"): 1, ("FN", "b"): 1,
    }


def test_model_agreement_exact_fractions() -> None:
    predictions = {
        "A": np.array([0, 0, 1, 1]),
        "B": np.array([0, 1, 1, 1]),
        "C": np.array([1, 1, 0, 0]),
    }
    mains = {
        "A": np.array([0, 1, 2, 3]),
        "B": np.array([0, 1, 0, 0]),
        "C": np.array([0, 1, 2, 3]),
    }
    frame = model_agreement(predictions, mains)
    assert list(frame.columns) == [
        "model_a", "model_b", "prediction_agreement", "main_feature_agreement"
    ]
    assert frame.values.tolist() == [
        ["A", "B", 0.75, 0.5],
        ["A", "C", 0.0, 1.0],
        ["B", "C", 0.25, 0.5],
    ]


def test_model_agreement_refuses_mismatched_lengths() -> None:
    with pytest.raises(ValueError, match="different sample counts"):
        model_agreement(
            {"A": np.array([0, 1]), "B": np.array([0])},
            {"A": np.array([0, 1]), "B": np.array([0])},
        )


def _utilisation(shares: dict[str, list[float]]) -> pd.DataFrame:
    """A utilisation frame over features a, b, c from per-outcome shares (missing -> empty)."""
    rows = []
    for outcome in OUTCOMES:
        for feature, share in zip("abc", shares.get(outcome, [0.0, 0.0, 0.0]), strict=True):
            rows.append({"outcome": outcome, "feature": feature, "count": 0, "share": share})
    return pd.DataFrame(rows)


def test_utilisation_distance_identical_disjoint_and_empty() -> None:
    maps, y_true, y_pred = _four_maps()
    frame = feature_utilisation(maps, y_true, y_pred, ["a", "b", "c"])
    same = utilisation_distance(frame, frame)
    assert same["outcome"].tolist() == list(OUTCOMES)
    assert same["js_distance"].tolist()[:3] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert math.isnan(same["js_distance"].iloc[3])  # FN is empty

    a = _utilisation({"TP": [1.0, 0.0, 0.0], "TN": [1.0, 0.0, 0.0], "FP": [0.5, 0.5, 0.0]})
    b = _utilisation({"TP": [0.0, 1.0, 0.0], "TN": [0.5, 0.5, 0.0], "FN": [0.0, 0.0, 1.0]})
    distance = utilisation_distance(a, b)["js_distance"].tolist()
    # TP disjoint -> 1. TN: p = (1, 0), q = (1/2, 1/2), mixture (3/4, 1/4):
    # JSD = 1/2 log2(4/3) + 1/2 (1/2 log2(2/3) + 1/2 log2(2)) = 0.3112781,
    # distance = sqrt(JSD) = 0.5579230.
    assert distance[0] == pytest.approx(1.0)
    assert distance[1] == pytest.approx(0.5579230, abs=1e-6)
    assert math.isnan(distance[2])  # FP empty in b
    assert math.isnan(distance[3])  # FN empty in a


def test_seed_summary_and_format() -> None:
    mean, std = seed_summary([0.8, 0.9])
    assert mean == pytest.approx(0.85)
    assert std == pytest.approx(math.sqrt(0.005))  # (0.05^2 + 0.05^2) / (2 - 1)
    assert seed_summary([0.84]) == (0.84, 0.0)
    with pytest.raises(ValueError):
        seed_summary([])
    assert format_mean_std(0.8512, 0.0071) == "0.85 ± 0.01"
    assert format_mean_std(0.5, 0.0, digits=3) == "0.500 ± 0.000"


def test_an_all_zero_map_has_no_main_feature_and_is_not_counted():
    from kinodyn.evaluation import NO_FEATURE, empty_map_counts

    maps = np.zeros((3, 2, 2))
    maps[0, 1, 0] = 0.5  # row 1
    # maps[1] all zero: Grad-CAM found no positive evidence
    maps[2, 0, 1] = 1.0  # row 0
    np.testing.assert_array_equal(main_feature(maps), [1, NO_FEATURE, 0])
    y_true, y_pred = np.array([0, 0, 0]), np.array([0, 0, 0])  # three TP
    utilisation = feature_utilisation(maps, y_true, y_pred, ["a", "b"])
    tp = utilisation[utilisation["outcome"] == "TP"]
    assert tp["count"].tolist() == [1, 1] and tp["share"].tolist() == [1 / 3, 1 / 3]
    assert empty_map_counts(maps, y_true, y_pred) == {"TP": 1, "TN": 0, "FP": 0, "FN": 0}
