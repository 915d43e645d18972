"""DVC reruns exactly what a change touches (real dvc, throwaway copy, real data)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA_STAGES, BuiltProject
from pipeline_copy import copy_built, dvc, ran_stages, set_param

from kinodyn.data.loader import load_split
from kinodyn.pipeline.artifacts import read_npz, read_parquet


@pytest.mark.slow
def test_selective_reruns_and_outputs_equal_the_loader(cutting_data_stages: BuiltProject,
                                                       tmp_path, real_data):
    # the session's copy with the real cutting data, composed, its data stages run once
    first = cutting_data_stages.repro_log
    assert ran_stages(first) == DATA_STAGES
    project = copy_built(cutting_data_stages.root, tmp_path / "repo")
    assert "up to date" in dvc(project, "status", *DATA_STAGES)

    # what the stages wrote is what the notebook loader returns
    labels = read_parquet(project / "data/processed/labels.parquet")
    images = read_npz(project / "data/processed/images/random.npz")
    loaded = load_split(project / "params.yaml", "random", raw_dir=real_data / "cutting_datasets",
                        descriptions=real_data / "dataset_descriptions.csv")
    train = labels[(labels["split"] == "random") & (labels["side"] == "train")]
    assert len(train) == 9179
    np.testing.assert_array_equal(
        images["train_images"][train["image_index"].to_numpy()], loaded.train.images)
    np.testing.assert_array_equal(train["label"].to_numpy(), loaded.train.labels)
    np.testing.assert_array_equal(train["trial"].to_numpy(str), loaded.train.trial)

    set_param(project, "encode.colormap", "viridis")
    recolored = dvc(project, "repro", *DATA_STAGES)
    assert ran_stages(recolored) == {"encode"}
    assert "up to date" in dvc(project, "status", *DATA_STAGES)

    set_param(project, "label.horizon", 2)
    relabelled = dvc(project, "repro", *DATA_STAGES)
    # the trial-length check that needs H is in label, so only label reruns
    assert ran_stages(relabelled) == {"label"}
    assert "Stage 'ingest' didn't change" in relabelled
    assert "up to date" in dvc(project, "status", *DATA_STAGES)
