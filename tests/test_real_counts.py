"""Exact sample counts on the authors' real data (docs/pipeline.md, M = 10)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.data.ingest import ingest
from kinodyn.data.loader import load_split
from kinodyn.names.features import PAPER_FEATURES
from kinodyn.pipeline.params import read_params

#: The real data's settings (conf/dataset/cutting.yaml): M = 10, seismic, the label on p_z.
CUTTING = read_params(compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"]))


@pytest.fixture(scope="module")
def ingested(real_data):
    return ingest(real_data / "cutting_datasets", real_data / "dataset_descriptions.csv",
                  ["zucchini", "potato", "carrot"], "zucchini", block_size=10, max_horizon=3,
                  layout=PAPER_FEATURES)


@pytest.mark.parametrize(("split", "horizon", "train", "test"), [
    ("random", 3, (5173, 4006), (1446, 1380)),
    ("zucchini_out", 2, (5830, 5303), (811, 105)),
])
def test_sample_counts_match_the_paper(real_data, split, horizon, train, test):
    assert CUTTING.label.horizon_of(split) == horizon  # the split's own H
    data = load_split(CUTTING, split, raw_dir=real_data / "cutting_datasets",
                      descriptions=real_data / "dataset_descriptions.csv")
    assert len(data.train) == sum(train) and len(data.test) == sum(test)
    assert tuple(np.bincount(data.train.labels)) == train
    assert tuple(np.bincount(data.test.labels)) == test
    assert data.train.images.shape == (sum(train), 3, 9, 10)
    assert data.train.images.dtype == np.float32
    assert set(data.train.trial).isdisjoint(data.test.trial)


def test_trials_are_stored_once_with_their_metadata(ingested):
    trials = ingested.trials.set_index("trial")
    assert len(trials) == 44
    assert trials["folders"].str.count(",").eq(1).all()  # each trial sits in two split folders
    assert trials.loc["06_05/01", "object"] == "zucchini"
    assert trials.loc["06_05/01", "Ka"] == 0.005
    assert trials["object"].isna().sum() == 1 and pd.isna(trials.loc["12_05/25", "object"])
    assert trials["object"].value_counts().to_dict() == {"potato": 19, "carrot": 14,
                                                         "zucchini": 10}
    assert len(ingested.rows) == trials["n_rows"].sum()
    assert trials["n_rows"].min() == 632 and trials["n_rows"].max() == 5028


def test_splits(ingested):
    splits = ingested.splits
    sizes = {name: (len(s["train"]), len(s["test"])) for name, s in splits.items()}
    assert sizes == {"random": (34, 10), "zucchini_out": (34, 10), "loo_zucchini": (34, 10),
                     "loo_potato": (24, 19), "loo_carrot": (29, 14)}
    # the folder split that holds zucchini out is the leave-one-object-out zucchini fold
    assert splits["zucchini_out"] == splits["loo_zucchini"]
    # the undescribed trial trains the zucchini fold and is left out of the other two
    assert "12_05/25" in splits["loo_zucchini"]["train"]
    for fold in ("loo_potato", "loo_carrot"):
        assert "12_05/25" not in splits[fold]["train"] + splits[fold]["test"]
