"""Relative blocks and labels on a tiny hand-made trial (docs/pipeline.md items 2-6)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from kinodyn.data.blocks import relative_blocks, trial_blocks
from kinodyn.data.labels import binary_labels, inhibited_blocks, multiclass_labels
from kinodyn.data.splits import label_blocks
from kinodyn.names.features import PAPER_FEATURES


def tiny_trial() -> np.ndarray:
    """11 rows x 9 features, M = 2 -> 5 full blocks (rows 0-9), row 10 dropped.

    p_z (column 2) is 100, 99, | 98, 97, | 97, 97, | 96, 95, | 95, 95, | 7
    p_x (column 0) is the row number; every force/input column is 10 * row + column.
    """
    rows = np.zeros((11, 9))
    rows[:, 0] = np.arange(11)
    rows[:, 2] = [100, 99, 98, 97, 97, 97, 96, 95, 95, 95, 7]
    for column in range(3, 9):
        rows[:, column] = 10 * np.arange(11) + column
    return rows


def test_relative_blocks_subtract_the_previous_blocks_last_position():
    relative = relative_blocks(tiny_trial(), 2, PAPER_FEATURES.relative_rows)
    assert relative.shape == (4, 2, 9)  # blocks 1..4 of 5; block 0 dropped
    # relative block 0 = raw block 1 (rows 2, 3) minus row 1: p_z 98-99, 97-99
    np.testing.assert_array_equal(relative[:, :, 2], [[-1, -2], [0, 0], [-1, -2], [0, 0]])
    # p_x: rows 2,3 minus 1; rows 4,5 minus 3; ...
    np.testing.assert_array_equal(relative[:, :, 0], [[1, 2], [1, 2], [1, 2], [1, 2]])
    # forces and inputs are untouched: relative block 0 holds raw rows 2 and 3
    np.testing.assert_array_equal(relative[0, :, 3], [23, 33])
    np.testing.assert_array_equal(relative[3, :, 8], [88, 98])


def test_binary_labels_take_the_block_h_ahead():
    relative = relative_blocks(tiny_trial(), 2, PAPER_FEATURES.relative_rows)
    inhibited = inhibited_blocks(relative, row=2, threshold=0.5)
    np.testing.assert_array_equal(inhibited, [False, True, False, True])
    # n_rel = 4, H = 1 -> samples k = 0..2 with the state of blocks 1..3
    np.testing.assert_array_equal(binary_labels(inhibited, 1), [1, 0, 1])
    np.testing.assert_array_equal(binary_labels(inhibited, 2), [0, 1])
    # threshold is inclusive: |Δp_z| = 2 at the last row of blocks 0 and 2
    np.testing.assert_array_equal(inhibited_blocks(relative, 2, 2.0), [True] * 4)
    np.testing.assert_array_equal(inhibited_blocks(relative, 2, 1.999), [False, True, False, True])
    with pytest.raises(ValueError, match="horizon"):
        binary_labels(inhibited, 0)


def test_multiclass_labels_are_the_first_inhibited_step():
    inhibited = np.array([False, False, True, False, True, True, False, False])
    # k=0: h=1 F, h=2 T -> 2; k=1: h=1 T -> 1; k=2: h=1 F, h=2 T -> 2; k=3: 1; k=4: 1
    np.testing.assert_array_equal(multiclass_labels(inhibited, 2), [2, 1, 2, 1, 1, 0])
    # H = 3: k=0 -> 2, k=1 -> 1, k=2 -> 2, k=3 -> 1, k=4 -> 1
    np.testing.assert_array_equal(multiclass_labels(inhibited, 3), [2, 1, 2, 1, 1])
    # binary H-label is 1 exactly where block k + H is inhibited, independent of earlier steps
    np.testing.assert_array_equal(binary_labels(inhibited, 3), [0, 1, 1, 0, 0])


def test_label_blocks_counts_and_image_index_across_two_trials():
    frames = []
    for trial, n_rows in (("a/01", 11), ("b/02", 8)):
        frame = pd.DataFrame(tiny_trial()[:n_rows], columns=list(PAPER_FEATURES.names))
        frame.insert(0, "trial", trial)
        frames.append(frame)
    rows = pd.concat(frames, ignore_index=True)
    blocks = trial_blocks(rows, ["a/01", "b/02"], block_size=2, layout=PAPER_FEATURES)
    # floor(11/2) - 1 = 4 and floor(8/2) - 1 = 3 relative blocks
    np.testing.assert_array_equal(blocks.block, [0, 1, 2, 3, 0, 1, 2])
    labelled = label_blocks(blocks, horizon=1, feature="p_z", threshold=0.5,
                             layout=PAPER_FEATURES)
    # floor(R/M) - 1 - H samples per trial: 3 + 2
    assert labelled["trial"].tolist() == ["a/01"] * 3 + ["b/02"] * 2
    assert labelled["block"].tolist() == [0, 1, 2, 0, 1]
    assert labelled["image_index"].tolist() == [0, 1, 2, 4, 5]
    assert labelled["label"].tolist() == [1, 0, 1, 1, 0]
