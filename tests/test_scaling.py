"""The training scaler equals scikit-learn's MinMaxScaler; the visual scaler keeps group ratios."""

from __future__ import annotations

import numpy as np
from sklearn.preprocessing import MinMaxScaler as SkMinMaxScaler

from kinodyn.data.scaling import fit_minmax, fit_visual, scalers_from_json
from kinodyn.names.features import PAPER_FEATURES

FEATURES, GROUPS = PAPER_FEATURES.block_names, PAPER_FEATURES.groups


def test_training_scaler_equals_sklearn_bit_for_bit():
    generator = np.random.default_rng(7)
    train = generator.normal(size=(500, 9)) * np.array([1e-4, 1e-3, 1e-2, 1, 2, 3, 4, 5, 6])
    train[:, 4] = 2.5  # a constant feature: zero range, scale 1
    test = generator.normal(size=(50, 9)) * 3
    ours = fit_minmax(train, FEATURES)
    reference = SkMinMaxScaler().fit(train)
    np.testing.assert_array_equal(ours.transform(train), reference.transform(train))
    np.testing.assert_array_equal(ours.transform(test), reference.transform(test))
    np.testing.assert_array_equal(ours.scale, reference.scale_)


def test_visual_scaler_uses_the_groups_range():
    rows = np.array([
        [0.0, -2.0, 1.0, 10.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        [2.0, 0.0, 0.0, 20.0, 5.0, -10.0, 1.0, 1.0, 1.0],
    ])
    visual = fit_visual(rows, GROUPS, FEATURES)
    # displacement group spans [-2, 2], force group [-10, 20], input group constant (range 1)
    np.testing.assert_array_equal(visual.group_min, [-2, -2, -2, -10, -10, -10, 1, 1, 1])
    np.testing.assert_array_equal(visual.group_max, [2, 2, 2, 20, 20, 20, 1, 1, 1])
    np.testing.assert_array_equal(
        visual.transform(rows[1]), [1.0, 0.5, 0.5, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0])


def test_scalers_round_trip_through_json_exactly():
    generator = np.random.default_rng(3)
    rows = generator.normal(size=(40, 9))
    training, visual = fit_minmax(rows, FEATURES), fit_visual(rows, GROUPS, FEATURES)
    import json

    payload = json.loads(json.dumps({"training": training.to_json(), "visual": visual.to_json()}))
    training_back, visual_back = scalers_from_json(payload)
    np.testing.assert_array_equal(training_back.transform(rows), training.transform(rows))
    np.testing.assert_array_equal(visual_back.transform(rows), visual.transform(rows))
