"""Runs: the test side never reaches training or selection; the ConvLSTM sees real sequences."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch

from kinodyn.learn.checkpoints import load_checkpoint
from kinodyn.learn.experiment import RunSpec, side_inputs, train_run
from kinodyn.pipeline.artifacts import write_npz

TRIALS = {"train": ["a/01", "a/02", "a/03", "a/04", "a/05"], "test": ["z/01"]}
BLOCKS_PER_TRIAL = 8


def toy_side(side: str, generator: np.random.Generator) -> tuple[np.ndarray, pd.DataFrame]:
    trials = TRIALS[side]
    frames = generator.uniform(size=(len(trials) * BLOCKS_PER_TRIAL, 3, 9, 10)).astype(np.float32)
    rows = []
    for t, trial in enumerate(trials):
        for block in range(BLOCKS_PER_TRIAL - 1):  # H = 1: the last block has no sample
            rows.append({"split": "toy", "side": side, "trial": trial, "block": block,
                         "image_index": t * BLOCKS_PER_TRIAL + block,
                         "label": int(frames[t * BLOCKS_PER_TRIAL + block, 0, 2].mean() > 0.5)})
    return frames, pd.DataFrame(rows)


def spec(architecture: str = "eventnet_c") -> RunSpec:
    return RunSpec(model="toy", seed=0, architecture=architecture, split="toy",
                   learning_rate=1e-3, epochs=2, batch_size=8, selection="validation",
                   validation_fraction=0.4, features=tuple(f"f{row}" for row in range(9)))


def test_training_never_reads_the_test_side(tmp_path):
    generator = np.random.default_rng(0)
    train_frames, train_labels = toy_side("train", generator)
    test_frames, test_labels = toy_side("test", generator)
    # 1: the images file holds no test arrays at all, the labels no test rows
    write_npz(tmp_path / "only_train" / "toy.npz", {"train_images": train_frames})
    curve_a = train_run(spec(), tmp_path / "only_train", train_labels, tmp_path / "a.safetensors")
    # 2: test arrays and rows present, filled with garbage that would change any fit
    write_npz(tmp_path / "with_test" / "toy.npz", {
        "train_images": train_frames, "test_images": np.full_like(test_frames, np.nan)})
    garbage = test_labels.assign(label=1 - test_labels["label"])
    curve_b = train_run(spec(), tmp_path / "with_test", pd.concat([train_labels, garbage]),
                        tmp_path / "b.safetensors")
    # the same weights and training facts; only the digest of the files it read differs
    state_a, metadata_a = load_checkpoint(tmp_path / "a.safetensors")
    state_b, metadata_b = load_checkpoint(tmp_path / "b.safetensors")
    assert list(state_a) == list(state_b)
    assert all(torch.equal(state_a[name], state_b[name]) for name in state_a)
    assert metadata_a.pop("inputs_sha256") != metadata_b.pop("inputs_sha256")
    assert metadata_a == metadata_b
    assert curve_a == curve_b
    assert [r["epoch"] for r in curve_a] == [1, 2]
    assert sum(r["selected"] for r in curve_a) == 1


def test_convlstm_inputs_are_three_consecutive_frames_of_one_trial():
    frames = np.arange(2 * BLOCKS_PER_TRIAL, dtype=np.float32)[:, None, None, None] * np.ones(
        (1, 3, 9, 10), dtype=np.float32)  # frame i is filled with the value i
    labels = pd.DataFrame({"trial": ["a"] * 7 + ["b"] * 7,
                           "block": list(range(7)) * 2,
                           "image_index": list(range(7)) + list(range(8, 15)),
                           "label": [0, 1] * 7})
    inputs = side_inputs(frames, labels, "eventnet_clstm")
    assert inputs.x.shape == (10, 3, 3, 9, 10)  # blocks 0 and 1 of each trial have no history
    frame_values = inputs.x[:, :, 0, 0, 0]
    expected = [[i - 2, i - 1, i] for i in list(range(2, 7)) + list(range(10, 15))]
    np.testing.assert_array_equal(frame_values, expected)
    assert inputs.trial.tolist() == ["a"] * 5 + ["b"] * 5
    np.testing.assert_array_equal(inputs.y, [0, 1, 0, 1, 0, 1, 0, 1, 0, 1])


def test_cnn_inputs_are_the_sample_frames():
    frames = np.arange(4, dtype=np.float32)[:, None, None, None] * np.ones((1, 3, 9, 10),
                                                                           dtype=np.float32)
    labels = pd.DataFrame({"trial": ["a", "a"], "block": [0, 2], "image_index": [1, 3],
                           "label": [1, 0]})
    inputs = side_inputs(frames, labels, "eventnet_c")
    np.testing.assert_array_equal(inputs.x[:, 0, 0, 0], [1.0, 3.0])
    with pytest.raises(ValueError, match="eventnet_c"):
        side_inputs(frames, labels, "resnet")
