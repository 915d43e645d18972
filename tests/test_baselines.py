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
from kinodyn.data.scaling import scalers_from_json
from kinodyn.data.splits import side_blocks
from kinodyn.learn.baselines import block_summaries, persistence, shifted_labels, summary_model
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
