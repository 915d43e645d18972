"""The training protocols of train.selection: refit and the authors' (optimistic) protocol
(docs/pipeline.md item 13), on hand-made data with exact expectations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
import torch
from test_ensemble import _members
from test_experiment import TRIALS, spec, toy_side

from kinodyn.learn.checkpoints import load_checkpoint
from kinodyn.learn.ensemble import train_ensemble
from kinodyn.learn.experiment import prepare_run, train_ensemble_runs, train_run
from kinodyn.learn.training import seeded_model, train_classifier
from kinodyn.names.protocols import carves_validation, loop_selection
from kinodyn.pipeline.artifacts import write_npz


@pytest.fixture()
def toy_images(tmp_path):
    generator = np.random.default_rng(0)
    train_frames, train_labels = toy_side("train", generator)
    test_frames, test_labels = toy_side("test", generator)
    write_npz(tmp_path / "images" / "toy.npz", {"train_images": train_frames,
                                                "test_images": test_frames})
    return tmp_path / "images", pd.concat([train_labels, test_labels], ignore_index=True)


def test_the_loop_selection_of_each_protocol() -> None:
    assert [loop_selection(p) for p in ("validation", "last", "refit", "test")] == [
        "validation", "last", "validation", "validation"]
    assert [carves_validation(p) for p in ("validation", "last", "refit", "test")] == [
        True, True, True, False]
    with pytest.raises(ValueError, match="train.selection must be one of validation, last, "
                                         "refit, test, got 'best'"):
        loop_selection("best")


def test_refit_trains_again_on_every_training_trial_for_the_chosen_epochs(toy_images,
                                                                         tmp_path) -> None:
    images, labels = toy_images
    refit = dataclasses.replace(spec(), selection="refit", epochs=3)
    curve = train_run(refit, images, labels, tmp_path / "refit.safetensors")
    # the curve and the chosen epoch E are those of the validation protocol's training
    validated = train_run(dataclasses.replace(refit, selection="validation"), images, labels,
                          tmp_path / "validation.safetensors")
    assert curve == validated
    chosen = next(r["epoch"] for r in curve if r["selected"])
    # the kept model: the same initial weights trained on fit + validation trials, E epochs
    run = prepare_run(refit, images, labels)
    model = seeded_model("eventnet_c", 9, 10, seed=refit.init_seed)
    x = torch.from_numpy(np.concatenate([run.fit.x, run.validation.x]))
    y = torch.from_numpy(np.concatenate([run.fit.y, run.validation.y]))
    expected = train_classifier(model, x, y, None, None, dataclasses.replace(
        run.config, epochs=chosen, selection="last"))
    state, metadata = load_checkpoint(tmp_path / "refit.safetensors")
    assert all(torch.equal(state[name], value) for name, value in expected.state_dict.items())
    assert metadata["selected_epoch"] == chosen
    # every training trial: 5 trials x 7 samples (8 blocks, H = 1)
    assert len(TRIALS["train"]) == 5 and metadata["n_fit"] == 35


def test_refit_ensembles_equal_their_runs_refitted_alone(toy_images, tmp_path) -> None:
    images, labels = toy_images
    specs = [dataclasses.replace(spec(), selection="refit", epochs=3, seed=s,
                                 learning_rate=1e-3 * (s + 1)) for s in (0, 1)]
    together = [tmp_path / f"together-{s.seed}.safetensors" for s in specs]
    train_ensemble_runs(specs, images, labels, together)
    for run_spec, path in zip(specs, together, strict=True):
        alone = tmp_path / f"alone-{run_spec.seed}.safetensors"
        train_run(run_spec, images, labels, alone)
        state, metadata = load_checkpoint(path)
        expected, expected_metadata = load_checkpoint(alone)
        assert metadata == expected_metadata
        assert all(torch.allclose(state[n], expected[n], atol=1e-5, rtol=0) for n in state)


def test_an_ensemble_member_with_fewer_epochs_stops_where_its_own_loop_stops() -> None:
    members = _members("eventnet_c", (3, 9, 10), [17, 20])
    members[0] = dataclasses.replace(members[0], config=dataclasses.replace(
        members[0].config, epochs=1, selection="last"))
    members[1] = dataclasses.replace(members[1], config=dataclasses.replace(
        members[1].config, epochs=3, selection="last"))
    results = train_ensemble(members)
    assert [len(r.history) for r in results] == [1, 3]
    for member, result in zip(members, results, strict=True):
        alone = train_classifier(member.model, member.train_x, member.train_y, member.val_x,
                                 member.val_y, member.config)
        assert result.selected_epoch == alone.selected_epoch == member.config.epochs
        assert all(torch.allclose(result.state_dict[n], v, atol=1e-5, rtol=0)
                   for n, v in alone.state_dict.items())


def test_the_authors_protocol_trains_on_every_training_trial_and_validates_on_test(
        toy_images) -> None:
    images, labels = toy_images
    run = prepare_run(dataclasses.replace(spec(), selection="test"), images, labels)
    train_rows = labels[labels["side"] == "train"]
    test_rows = labels[labels["side"] == "test"]
    assert sorted(set(run.fit.trial)) == sorted(train_rows["trial"].unique())
    assert len(run.fit.y) == len(train_rows)
    assert sorted(set(run.validation.trial)) == sorted(test_rows["trial"].unique())
    assert run.validation.y.tolist() == test_rows["label"].tolist()
    assert run.validation_trials == [] and run.config.selection == "validation"
