"""Table I's baselines (kinodyn.learn.baselines): persistence and the block-summary model, by
hand on a toy trial and on the real cutting data, where the persistence numbers are the ones
an outside check found (random split, H = 3: 0.838 / 0.830 on 2,796 of the 2,826 test samples;
zucchini held out, H = 2: 0.931 / 0.468)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import BuiltProject
from sklearn.metrics import f1_score

from kinodyn.data.blocks import BlockSet
from kinodyn.data.scaling import MinMaxScaler, scalers_from_json
from kinodyn.data.splits import side_blocks
from kinodyn.learn.baselines import (
    HIDDEN_STATE,
    block_summaries,
    hidden_state_features,
    hidden_state_oracle,
    persistence,
    rows_summary_f1,
    shifted_labels,
    summary_model,
    trees_f1,
)
from kinodyn.pipeline.artifacts import read_json, read_parquet
from kinodyn.pipeline.params import load_params, read_params


def toy() -> tuple[BlockSet, pd.DataFrame]:
    """One trial of six relative blocks (M = 2 rows, L = 2 features); feature 0's last row is
    0.0, 0.5, 0.0, 0.0, 0.5, 0.5: blocks 0, 2, 3 inhibited at threshold 0.1. H = 2 gives
    samples 0..3, labelled with the states of blocks 2..5: 1, 1, 0, 0."""
    last = np.array([0.0, 0.5, 0.0, 0.0, 0.5, 0.5])
    values = np.zeros((6, 2, 2))
    values[:, 1, 0] = last
    values[:, :, 1] = np.arange(12).reshape(6, 2)
    blocks = BlockSet(values, np.array(["t"] * 6), np.arange(6))
    samples = pd.DataFrame({"horizon": 2, "trial": "t", "block": np.arange(4),
                            "image_index": np.arange(4), "label": [1, 1, 0, 0]})
    return blocks, samples


def toy_state(n_trials: int) -> dict[str, np.ndarray]:
    """A hidden state of ``n_trials`` trials of 100 rows (M = 10): trial i's box is stuck at
    rows 0-39, slides at 0.004 m/s from row 40; contact force 1 N against a static limit of
    2 N; a phase commands 0.005 m/s at rows 40-79 (its final ramp 75-79), rest elsewhere; the
    rows tick every 5 ms up to row 50, every 3 ms from there."""
    rows = np.arange(100)
    one = {"time_s": np.where(rows <= 50, rows * 0.005, 0.25 + (rows - 50) * 0.003),
           "stuck": rows < 40, "box_velocity": np.where(rows < 40, 0.0, 0.004),
           "contact_force": np.ones(100), "static_limit": np.full(100, 2.0),
           "v_d": np.where((rows >= 40) & (rows < 80), 0.005, 0.0),
           "phase": np.where((rows >= 40) & (rows < 80), 0, -1).astype(np.int8),
           "ramp_end": (rows >= 75) & (rows < 80)}
    state = {name: np.stack([value] * n_trials) for name, value in one.items()}
    state["trial"] = np.array([f"t{i}" for i in range(n_trials)])
    return state


def test_the_hidden_state_features_of_a_sample() -> None:
    # sample k = 2, H = 2: block k ends at row 39 (rows 30-39: all stuck, force 1 N of 2 N, no
    # rise), the plan over rows 40-59 commands 0.005 m/s everywhere, the label reads row 59
    # (in the phase, not in its ramp); k = 4 ends at row 59 (sliding), the plan over rows 60-79
    # commands 0.005 m/s, and the label reads row 79 (the phase's last row, in its final ramp).
    # The label's block: rows 50-59 (k = 2), 1 row of 5 ms and 9 of 3 ms, 0.032 s; rows 70-79
    # (k = 4), 0.030 s; the travel over it at the box's speed (0, 0.004 m/s) and the command's
    features = hidden_state_features(toy_state(1), 0, np.array([2, 4]), 10, 2)
    assert len(HIDDEN_STATE) == features.shape[1] == 17
    np.testing.assert_allclose(features, [  # means of 20 rows: to their last bit or so
        [1.0, 1.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.005, 0.005, 0.005, 1.0, 0.005, 1.0, 0.0,
         0.032, 0.0, 0.005 * 0.032],
        [0.0, 0.0, 0.004, 0.5, 1.0, 0.0, 0.005, 0.005, 0.005, 0.005, 1.0, 0.005, 1.0, 1.0,
         0.030, 0.004 * 0.030, 0.005 * 0.030]], rtol=1e-12, atol=1e-15)
    # k = 5 ends at row 69 and looks over rows 70-89: half commanded (70-79), at 0.0025 m/s
    [later] = hidden_state_features(toy_state(1), 0, np.array([5]), 10, 2)
    np.testing.assert_allclose(later[7:11], [0.0025, 0.0, 0.005, 0.5], rtol=1e-12, atol=0)


def test_the_oracle_learns_a_label_the_plan_decides() -> None:
    # the label: no phase commands the row the label reads (samples k = 0..6, H = 2: rows
    # 39..99 by 10; commanded at 49..79 -> k = 1..4 labelled 0). Seven training trials give
    # both classes the 20 samples a leaf of the trees needs.
    state = toy_state(8)
    label = [1, 0, 0, 0, 0, 1, 1]
    samples = pd.DataFrame({"horizon": 2, "trial": np.repeat(state["trial"], 7),
                            "block": np.tile(np.arange(7), 8), "label": label * 8})
    train, test = samples[samples["trial"] != "t7"], samples[samples["trial"] == "t7"]
    result = hidden_state_oracle(state, train.iloc[::-1], test.iloc[::-1], 10)
    assert result.name == "hidden_state" and result.block.tolist() == list(range(7))
    assert result.predicted.tolist() == label == result.label.tolist()
    with pytest.raises(ValueError, match="trial t9: not in the simulator's hidden-state"):
        hidden_state_oracle(state, train.assign(trial="t9"), test, 10)


def test_the_rows_model_reads_only_its_rows() -> None:
    # 45 training samples (25 inhibited) and 20 test samples (10): row 1 is the label itself,
    # row 0 the same everywhere. On row 1 the trees are right everywhere; on row 0 they can
    # only predict the majority, C = 1: F1 C=1 = 2 * 25 / (2 * 25 + 20) on the training side,
    # 2 * 10 / (2 * 10 + 10) on the test side.
    def side(labels: list[int], trial: str) -> tuple[BlockSet, pd.DataFrame]:
        values = np.full((len(labels), 2, 2), 0.5)
        values[:, :, 1] = np.asarray(labels)[:, None]
        samples = pd.DataFrame({"trial": trial, "block": np.arange(len(labels)),
                                "image_index": np.arange(len(labels)), "label": labels})
        return BlockSet(values, np.array([trial] * len(labels)), np.arange(len(labels))), samples

    train, test = side([1] * 25 + [0] * 20, "a"), side([1] * 10 + [0] * 10, "b")
    scaler = MinMaxScaler(np.zeros(2), np.ones(2), ("f0", "f1"))
    assert rows_summary_f1(*train, *test, scaler, (1,)).rows == (1.0, 1.0)
    result = rows_summary_f1(*train, *test, scaler, (0,), permutations=3)
    assert result.rows == pytest.approx((50 / 70, 20 / 30))
    assert result.gap == pytest.approx(50 / 70 - 20 / 30)
    # the chance level: the same trees on the same features, each side's labels permuted by
    # default_rng([0, k]) (the training side first); a constant row predicts the majority
    # whatever the order of the labels, so every permutation gives the rows' own pair
    labels = (train[1]["label"].to_numpy(), test[1]["label"].to_numpy())
    for k, pair in enumerate(result.chance):
        rng = np.random.default_rng([0, k])
        permuted = rng.permutation(labels[0]), rng.permutation(labels[1])
        assert not np.array_equal(permuted[0], labels[0])
        assert pair == pytest.approx((50 / 70, 20 / 30))
    assert len(result.chance) == 3 and result.beyond_chance == pytest.approx(0.0)


def test_rows_that_tell_the_trials_apart_open_a_gap_beyond_chance() -> None:
    # Four training trials of 40 samples, each with a row constant over the trial (its
    # fingerprint 0.1, 0.2, 0.3, 0.4) and one label throughout (1, 0, 1, 0); the test trials
    # carry the same fingerprints with the opposite labels. The trees learn the trials: F1 C=1
    # 1.0 on the training side and 0.0 on the test side, a gap of 1. With the labels permuted
    # each fingerprint's 40 samples hold both labels, so the trees cannot fit them and the gap
    # beyond chance stays above 0.5.
    def side(fingerprints: list[float], labels: list[int], name: str
             ) -> tuple[BlockSet, pd.DataFrame]:
        count = 40 * len(labels)
        values = np.repeat(np.asarray(fingerprints), 40)[:, None, None] * np.ones((1, 2, 1))
        samples = pd.DataFrame({"trial": np.repeat([f"{name}{i}" for i in range(4)], 40),
                                "block": np.tile(np.arange(40), 4),
                                "image_index": np.arange(count),
                                "label": np.repeat(labels, 40)})
        return BlockSet(values, samples["trial"].to_numpy(), samples["block"].to_numpy()), samples

    fingerprints = [0.1, 0.2, 0.3, 0.4]
    train, test = side(fingerprints, [1, 0, 1, 0], "a"), side(fingerprints, [0, 1, 0, 1], "b")
    result = rows_summary_f1(*train, *test, MinMaxScaler(np.zeros(1), np.ones(1), ("f0",)), (0,))
    assert result.rows == (1.0, 0.0) and len(result.chance) == 5
    assert result.beyond_chance > 0.5
    # permutation k is default_rng([0, k])'s, the training side's labels first
    features = [block_summaries(part[0].values) for part in (train, test)]
    labels = [part[1]["label"].to_numpy() for part in (train, test)]
    rng = np.random.default_rng([0, 3])
    permuted = rng.permutation(labels[0]), rng.permutation(labels[1])
    assert result.chance[3] == trees_f1((features[0], permuted[0]), (features[1], permuted[1]))


def test_persistence_predicts_each_sample_as_its_own_blocks_state() -> None:
    blocks, samples = toy()
    result = persistence(blocks, samples, row=0, threshold=0.1)
    assert result.predicted.tolist() == [1, 0, 1, 1]  # the states of blocks 0..3
    assert result.label.tolist() == [1, 1, 0, 0] and result.block.tolist() == [0, 1, 2, 3]
    mask, predicted = shifted_labels(samples)  # samples 2, 3 have samples 0, 1 two earlier
    assert mask.tolist() == [False, False, True, True] and predicted.tolist() == [1, 1]
    assert predicted.tolist() == result.predicted[mask].tolist()


def test_block_summaries_are_five_per_feature() -> None:
    blocks, _ = toy()
    summaries = block_summaries(blocks.values[1:2])  # block 1: feature 0 rows 0, 0.5; 1: 2, 3
    assert summaries.tolist() == [[0.25, 0.25, 0.0, 0.5, 0.5, 2.5, 0.5, 2.0, 3.0, 1.0]]


def f1(label: np.ndarray, predicted: np.ndarray) -> list[float]:
    return [round(float(v), 4) for v in f1_score(label, predicted, average=None)]


@pytest.fixture(scope="module")
def cutting(cutting_data_stages: BuiltProject):
    root = cutting_data_stages.root
    params = read_params(load_params(root / "params.yaml"))
    return (params, read_parquet(root / "data/interim/rows.parquet"),
            read_json(root / "data/interim/splits.json"),
            read_json(root / "data/processed/scalers.json"),
            read_parquet(root / "data/processed/labels.parquet"))


@pytest.mark.parametrize(("split", "subset", "whole"), [
    ("random", [0.8378, 0.8302], [0.8371, 0.8301]),
    ("zucchini_out", [0.9313, 0.4683], [0.9295, 0.4722]),
])
def test_persistence_on_the_real_cutting_data(cutting, split, subset, whole) -> None:
    params, rows, splits, _, labels = cutting
    layout = params.dataset.layout
    test = labels[(labels["split"] == split) & (labels["side"] == "test")]
    blocks = side_blocks(rows, splits[split], params.encode.block_size, layout)["test"]
    result = persistence(blocks, test, layout.row(params.label.feature), params.label.threshold)
    mask, shifted = shifted_labels(test)
    horizon = params.label.horizon_of(split)
    assert (len(test) - mask.sum()) == horizon * len(set(test["trial"]))  # first H per trial
    assert shifted.tolist() == result.predicted[mask].tolist()
    assert f1(result.label[mask], result.predicted[mask]) == subset
    assert f1(result.label, result.predicted) == whole


def test_the_block_summary_model_on_the_real_random_split(cutting) -> None:
    params, rows, splits, scalers, labels = cutting
    blocks = side_blocks(rows, splits["random"], params.encode.block_size,
                         params.dataset.layout)
    sides = {side: labels[(labels["split"] == "random") & (labels["side"] == side)]
             for side in ("train", "test")}
    result = summary_model(blocks["train"], sides["train"], blocks["test"], sides["test"],
                           scalers_from_json(scalers["random"])[0])
    assert len(result.predicted) == 2826
    assert f1(result.label, result.predicted) == [0.8737, 0.8625]
