"""Model files belong to their run: every loader checks a checkpoint's identity (run, seed,
architecture, features, block size, training settings, training inputs) and its weights, and
refuses anything else in one line (kinodyn.learn.identity, kinodyn.explain.maps.load_model)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from test_experiment import spec, toy_side

from kinodyn.errors import ArtifactError
from kinodyn.explain.maps import expected_identity, explain_run, load_model
from kinodyn.learn.checkpoints import load_checkpoint, save_checkpoint
from kinodyn.learn.experiment import train_run
from kinodyn.learn.identity import check_models_folder
from kinodyn.pipeline.artifacts import write_npz

M = 10  # the toy images' block size (test_experiment.toy_side)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One epoch of EventNetC ``toy-s0`` and EventNetCLSTM ``toy-s0`` on the toy images."""
    folder = tmp_path_factory.mktemp("identity")
    generator = np.random.default_rng(0)
    frames, train_labels = toy_side("train", generator)
    test_frames, test_labels = toy_side("test", generator)
    write_npz(folder / "images" / "toy.npz", {"train_images": frames,
                                              "test_images": test_frames})
    labels = pd.concat([train_labels, test_labels], ignore_index=True)
    labels.to_parquet(folder / "labels.parquet")
    files = {"images": folder / "images", "labels": folder / "labels.parquet"}
    for architecture in ("eventnet_c", "eventnet_clstm"):
        run = dataclasses.replace(spec(architecture), epochs=1)
        files[architecture] = folder / f"{architecture}.safetensors"
        train_run(run, folder / "images", labels, files[architecture])
    return files


def expected(architecture: str = "eventnet_c", **changes: object):
    return expected_identity(dataclasses.replace(spec(architecture), epochs=1, **changes), M)


def test_the_checkpoint_records_what_it_was_trained_for(trained) -> None:
    _, metadata = load_checkpoint(trained["eventnet_c"])
    assert (metadata["run"], metadata["seed"], metadata["architecture"]) == ("toy-s0", 0,
                                                                             "eventnet_c")
    assert metadata["features"] == "f0,f1,f2,f3,f4,f5,f6,f7,f8"
    assert (metadata["n_features"], metadata["block_size"]) == (9, 10)
    assert json.loads(metadata["spec"])["epochs"] == 1
    assert len(metadata["inputs_sha256"]) == len(metadata["params_sha256"]) == 64
    model, _ = load_model(trained["eventnet_c"], expected())  # its own run: accepted
    assert not model.training


def test_a_convlstm_file_where_the_params_say_eventnetc_is_refused(trained) -> None:
    with pytest.raises(ArtifactError, match=r"eventnet_clstm.safetensors: not the model of run "
                       r"toy-s0: architecture eventnet_clstm, the params say eventnet_c; "
                       r"run `dvc repro train`$"):
        load_model(trained["eventnet_clstm"], expected("eventnet_c"))


def test_another_runs_file_is_refused(trained) -> None:
    with pytest.raises(ArtifactError, match=r"not the model of run toy-s1: it is run toy-s0's "
                       r"model, not toy-s1's; run"):
        load_model(trained["eventnet_c"], expected(seed=1))
    with pytest.raises(ArtifactError, match=r"trained with other learning_rate \(0.001, the "
                       r"params say 0.01\)"):
        load_model(trained["eventnet_c"], expected(learning_rate=1e-2))
    with pytest.raises(ArtifactError, match=r"features f0,f1,f2,f3,f4,f5,f6,f7,f8, the params "
                       r"say a,b"):
        load_model(trained["eventnet_c"], expected(features=("a", "b")))
    with pytest.raises(ArtifactError, match=r"block size M = 10, the params say 20"):
        load_model(trained["eventnet_c"], expected_identity(
            dataclasses.replace(spec(), epochs=1), 20))


def test_a_file_trained_on_other_images_is_refused_by_the_gradcam_stage(trained,
                                                                        tmp_path) -> None:
    labels = pd.read_parquet(trained["labels"])
    run = dataclasses.replace(spec(), epochs=1)
    explain_run(run, trained["images"], labels, trained["eventnet_c"], tmp_path / "ok.npz",
                methods=("paper",), batch_size=8)  # its own inputs: explained
    assert (tmp_path / "ok.npz").is_file()
    flipped = labels.assign(label=1 - labels["label"])
    with pytest.raises(ArtifactError, match=r"trained on other images or labels than the ones "
                       r"here; run `dvc repro train`$"):
        explain_run(run, trained["images"], flipped, trained["eventnet_c"], tmp_path / "x.npz",
                    methods=("paper",), batch_size=8)
    assert not (tmp_path / "x.npz").exists()


def rewritten(source: Path, target: Path, *, weights=None, **metadata: object) -> Path:
    state, recorded = load_checkpoint(source)
    recorded.update(metadata)
    for key in [key for key, value in metadata.items() if value is None]:
        del recorded[key]
    if weights is not None:
        weights(state)
    save_checkpoint(target, state, recorded)
    return target


def test_one_nan_weight_is_refused(trained, tmp_path) -> None:
    def poison(state: dict[str, torch.Tensor]) -> None:
        state["conv1.weight"].view(-1)[3] = float("nan")
    path = rewritten(trained["eventnet_c"], tmp_path / "nan.safetensors", weights=poison)
    with pytest.raises(ArtifactError, match=r"nan.safetensors: tensor conv1.weight holds 1 "
                       r"non-finite value \(NaN or inf\); the file is damaged"):
        load_model(path, expected())


@pytest.mark.parametrize(("change", "message"), [
    ({"spec": "{not json"}, r"checkpoint metadata spec is not JSON"),
    ({"architecture": "resnet"}, r"unknown architecture 'resnet' \(known: eventnet_c, "),
    ({"seed": "0"}, r"checkpoint metadata seed of the wrong type"),
    ({"inputs_sha256": None, "features": None},
     r"not a model file of this pipeline's train stage \(its metadata has no features, "
     r"inputs_sha256\)"),
    ({"features": "a,b,c"}, r"does not agree with itself"),
])
def test_damaged_metadata_is_one_line(trained, tmp_path, change, message) -> None:
    path = rewritten(trained["eventnet_c"], tmp_path / "bad.safetensors", **change)
    with pytest.raises(ArtifactError, match=message):
        load_model(path)


def test_a_models_folder_with_another_runs_file_is_refused(tmp_path) -> None:
    for name in ("c1-s0.safetensors", "c1-s1.safetensors", "p-s0.safetensors",
                 ".p-s1.safetensors.x1.tmp"):
        (tmp_path / name).write_bytes(b"")
    own = [tmp_path / "c1-s0.safetensors", tmp_path / "c1-s1.safetensors"]
    check_models_folder(tmp_path, [*own, tmp_path / "p-s0.safetensors",
                                   tmp_path / ".p-s1.safetensors.x1.tmp"])  # all its own
    with pytest.raises(ArtifactError) as refused:
        check_models_folder(tmp_path, own)
    assert str(refused.value) == (
        f"{tmp_path}: .p-s1.safetensors.x1.tmp, p-s0.safetensors not of a run of these params "
        "(another run's train stage, perhaps one still running after its dvc repro was "
        "killed, wrote there); run `dvc repro train`")
    for index in range(3):
        (tmp_path / f"q-s{index}.safetensors").write_bytes(b"")
    with pytest.raises(ArtifactError, match=r": \.p-s1\.safetensors\.x1\.tmp, p-s0\.safetensors, "
                       r"q-s0\.safetensors and 2 more not of a run"):
        check_models_folder(tmp_path, own)
