"""kinodyn.Predictor on the real cutting data: streaming == batch on every test trial, a bad
row mid-stream gets ingest's error and the stream goes on, ONNX parity, the CLI's files."""

from __future__ import annotations

import dataclasses
import json
import logging
import shutil
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from online_run import pipeline_checkout

import kinodyn
from kinodyn.data.blocks import relative_blocks
from kinodyn.data.ingest import Trial, read_trial
from kinodyn.errors import ArtifactError, ConfigError, RawDataError
from kinodyn.evaluation import main_feature
from kinodyn.explain.attributions import gradcam_maps, neutral_image, occlusion_rows
from kinodyn.explain.gradcam import grad_cam, hires_cam
from kinodyn.learn.experiment import side_inputs, side_labels
from kinodyn.online.cli import main as predict_main
from kinodyn.online.export import export_onnx, onnx_logits, onnx_session
from kinodyn.online.predictor import Predictor
from kinodyn.online.run import load_trained, run_files
from kinodyn.pipeline.artifacts import read_npz

MODELS = {"c1": "eventnet_c", "clstm": "eventnet_clstm"}


@pytest.fixture(scope="module")
def checkout(tmp_path_factory: pytest.TempPathFactory, real_data: Path) -> Path:
    return pipeline_checkout(tmp_path_factory.mktemp("pipeline"), real_data, MODELS)


class Collected(logging.Handler):
    """Every record it sees, as ``(logger, level, message)``."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.seen: list[tuple[str, str, str]] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.seen.append((record.name, record.levelname, record.getMessage()))


#: what the exports of :func:`exported` logged at INFO and above (as ``kinodyn predict`` logs),
#: and the Python warnings they raised
EXPORT_OUTPUT: dict[str, list] = {"records": [], "warnings": []}


@pytest.fixture(scope="module")
def exported(checkout: Path, tmp_path_factory: pytest.TempPathFactory
             ) -> dict[str, tuple[Path, Path]]:
    """Each run's ONNX graph and JSON sidecar (the export takes seconds: once per module)."""
    folder = tmp_path_factory.mktemp("onnx")
    trained = {model: Predictor.from_run("cutting", model, 0, checkout).trained
               for model in MODELS}
    root, handler = logging.getLogger(), Collected()
    level = root.level
    root.setLevel(logging.INFO)
    root.addHandler(handler)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            files = {model: export_onnx(trained[model], folder / f"{model}.onnx")
                     for model in MODELS}
    finally:
        root.removeHandler(handler)
        root.setLevel(level)
    EXPORT_OUTPUT.update(records=handler.seen, warnings=[str(w.message) for w in caught])
    return files


def test_an_export_logs_one_line_and_no_warning(exported: dict[str, tuple[Path, Path]]
                                                ) -> None:
    # torch.onnx, onnxscript and onnx_ir used to add about 17 lines to each success
    assert EXPORT_OUTPUT["records"] == [
        ("kinodyn.online.export", "INFO", f"wrote {onnx} and {meta}")
        for onnx, meta in exported.values()]
    assert EXPORT_OUTPUT["warnings"] == []


@pytest.fixture(scope="module")
def test_trials(checkout: Path) -> list[str]:
    return json.loads((checkout / "data" / "interim" / "splits.json").read_text())[
        "random"]["test"]


def trial_folder(real_data: Path, trial: str) -> Path:
    return real_data / "cutting_datasets" / "test" / trial


def row(predictor: Predictor, trial: Trial, i: int) -> dict[str, object]:
    """Row ``i`` of a trial as a stream delivers it (floats, as a ROS message holds them)."""
    values = dict(zip(predictor.layout.names, trial.features[i].tolist(), strict=True))
    return {"seq": int(trial.seq[i]), "stamp_ns": int(trial.stamp_ns[i]), **values}


def stream(predictor: Predictor, trial: Trial) -> pd.DataFrame:
    predictor.reset(trial.trial_id)
    results = [predictor.push(row(predictor, trial, i)) for i in range(len(trial.seq))]
    return predictor.table([r for r in results if r is not None], trial)


def test_kinodyn_exports_predictor_lazily() -> None:
    assert kinodyn.Predictor is Predictor


@pytest.mark.parametrize("model", list(MODELS))
def test_streaming_equals_batch_on_every_test_trial(checkout: Path, real_data: Path,
                                                    test_trials: list[str], model: str) -> None:
    predictor = Predictor.from_run("cutting", model, 0, checkout)
    assert len(test_trials) == 10
    for trial_id in test_trials:
        trial, batch = predictor.predict_trial(trial_folder(real_data, trial_id), trial_id)
        # R // M - 1 relative blocks; the ConvLSTM's first result is at block 2
        first = 2 if model == "clstm" else 0
        assert batch["block"].tolist() == list(range(first, len(trial.seq) // 10 - 1))
        pd.testing.assert_frame_equal(stream(predictor, trial), batch, check_exact=True)


def test_first_test_trial_has_the_hand_counted_blocks(checkout: Path, real_data: Path) -> None:
    predictor = Predictor.from_run("cutting", "c1", 0, checkout)
    trial, table = predictor.predict_trial(trial_folder(real_data, "06_05/01"), "06_05/01")
    assert len(trial.seq) == 860 and len(table) == 85  # 860 // 10 - 1
    assert table["first_row"].iloc[0] == 10 and table["stamp_ns"].iloc[0] == trial.stamp_ns[19]
    assert (table["label"].iloc[-3:] == -1).all() and (table["label"].iloc[:-3] >= 0).all()
    assert list(table.columns) == ["block", "first_row", "stamp_ns", "time_s", "p_inhibited",
                                   "predicted", "paper_row", "paper", "label"]


def corrupted_copy(real_data: Path, tmp_path: Path, file: str, data_row: int,
                   column: int, value: str) -> Path:
    """A copy of test trial 06_05/01 with one cell of ``file`` replaced."""
    folder = tmp_path / "06_05" / "01"
    shutil.copytree(trial_folder(real_data, "06_05/01"), folder)
    lines = (folder / file).read_text().splitlines()
    cells = lines[data_row + 1].split(",")
    cells[column] = value
    lines[data_row + 1] = ",".join(cells)
    (folder / file).write_text("\n".join(lines) + "\n")
    return folder


@pytest.mark.parametrize(("file", "column", "value", "key", "message"), [
    ("forces.txt", 5, "nan", "F_y", "trial 06_05/01, forces.txt, line 502, column "
     "'field.wrench.force.y': NaN or infinite value 'nan' (expected a finite number)"),
    ("f_ref.txt", 4, "1.2.3", "u_x", "trial 06_05/01, f_ref.txt, line 502, column "
     "'field.vector.x': non-numeric cell '1.2.3' (expected a finite number)"),
    ("positions.txt", 2, "1588763858930281524", "stamp_ns", "trial 06_05/01, positions.txt, "
     "line 502, column 'field.header.stamp': timestamp goes backwards (1588763858930281524 "
     "after "),
])
def test_a_bad_row_mid_stream_gets_ingests_error_and_the_stream_goes_on(
        checkout: Path, real_data: Path, tmp_path: Path, file: str, column: int, value: str,
        key: str, message: str) -> None:
    predictor = Predictor.from_run("cutting", "c1", 0, checkout)
    trial, batch = predictor.predict_trial(trial_folder(real_data, "06_05/01"), "06_05/01")
    with pytest.raises(RawDataError) as from_file:
        read_trial(corrupted_copy(real_data, tmp_path, file, 500, column, value), "06_05/01",
                   predictor.layout)
    assert str(from_file.value).startswith(message)
    predictor.reset("06_05/01")
    results = [predictor.push(row(predictor, trial, i)) for i in range(500)]
    bad = row(predictor, trial, 500) | {key: value if key != "stamp_ns" else int(value)}
    with pytest.raises(RawDataError) as from_stream:
        predictor.push(bad)
    assert str(from_stream.value) == str(from_file.value)
    # the next rows are the trial's own: every block, the one under way included, as batch
    results += [predictor.push(row(predictor, trial, i)) for i in range(500, len(trial.seq))]
    streamed = predictor.table([r for r in results if r is not None], trial)
    pd.testing.assert_frame_equal(streamed, batch, check_exact=True)


def test_a_run_of_another_dataset_is_refused_with_how_to_switch(checkout: Path) -> None:
    with pytest.raises(ConfigError, match=r"outputs are of dataset 'cutting', not 'pushing'; "
                       r"run `kinodyn config dataset=pushing && dvc repro train`"):
        Predictor.from_run("pushing", "p", 0, checkout)


def test_another_runs_model_file_is_refused_by_predict_and_export(checkout: Path) -> None:
    """The ConvLSTM's file copied over c1-s0: neither the run nor the architecture is c1-s0's
    (both predict and the ONNX export load through load_trained)."""
    files = run_files(checkout, "cutting", "c1", 0)
    copied = checkout / "models" / "copied" / "c1-s0.safetensors"
    copied.parent.mkdir(exist_ok=True)
    shutil.copy(checkout / "models" / "clstm-s0.safetensors", copied)
    with pytest.raises(ArtifactError, match=r"c1-s0.safetensors: not the model of run c1-s0: "
                       r"it is run clstm-s0's model, not c1-s0's; architecture eventnet_clstm, "
                       r"the params say eventnet_c; run `dvc repro train`$"):
        load_trained(dataclasses.replace(files, checkpoint=copied))


@pytest.mark.parametrize("model", list(MODELS))
def test_onnx_logits_equal_pytorchs_on_every_real_test_image(
        checkout: Path, exported: dict[str, tuple[Path, Path]], model: str) -> None:
    predictor = Predictor.from_run("cutting", model, 0, checkout)
    onnx_path, meta = exported[model]
    processed = checkout / "data" / "processed"
    frames = read_npz(processed / "images" / "random.npz")["test_images"]
    labels = side_labels(pd.read_parquet(processed / "labels.parquet"), "random", "test")
    x = side_inputs(frames, labels, MODELS[model]).x
    assert len(x) == (len(labels) if model == "c1" else len(labels) - 2 * 10)
    session = onnx_session(onnx_path)
    with torch.no_grad():
        expected = predictor.trained.model(torch.from_numpy(x)).numpy()
    np.testing.assert_allclose(onnx_logits(session, x), expected, rtol=0, atol=1e-5)
    sidecar = json.loads(meta.read_text())
    assert sidecar["input"]["shape"] == ([1, 3, 9, 10] if model == "c1" else [1, 3, 3, 9, 10])
    assert len(sidecar["colormap"]["rgb"]) == 256 + 3 and sidecar["block_size"] == 10
    if model == "c1":  # the closed-form Grad-CAM and HiResCAM are the library's
        model_ = predictor.trained.model
        signed = grad_cam(model_, torch.from_numpy(x), model_.target_layer).signed.numpy()
        logits, exported, hires = session.run(["logits", "gradcam", "hirescam"], {"images": x})
        np.testing.assert_allclose(exported, signed, rtol=0, atol=1e-5)
        library = hires_cam(model_, torch.from_numpy(x), model_.target_layer).signed.numpy()
        np.testing.assert_allclose(hires, library, rtol=0, atol=1e-5)
        # HiResCAM's cells add up to the predicted class's logit less its bias
        predicted = logits.argmax(axis=1)
        bias = model_.classifier.bias.detach().numpy()[predicted]
        np.testing.assert_allclose(hires.sum(axis=(1, 2)),
                                   logits[np.arange(len(x)), predicted] - bias, atol=1e-4)
        # row occlusion in closed form is captum's, with the mean of the run's training images
        train = side_inputs(read_npz(processed / "images" / "random.npz")["train_images"],
                            side_labels(pd.read_parquet(processed / "labels.parquet"), "random",
                                        "train"), MODELS[model]).x
        neutral = predictor.trained.neutral
        assert neutral is not None and neutral.shape == (3, 9, 10)
        np.testing.assert_array_equal(neutral.numpy(), neutral_image(torch.from_numpy(train)))
        (occluded,) = session.run(["occlusion"], {"images": x})
        np.testing.assert_allclose(occluded, occlusion_rows(model_, torch.from_numpy(x), None,
                                                            neutral), rtol=0, atol=1e-4)
        assert sidecar["outputs"] == ["logits", "gradcam", "hirescam", "occlusion"]


def test_sidecar_rebuilds_the_predictors_images_from_rows(
        checkout: Path, real_data: Path, exported: dict[str, tuple[Path, Path]]) -> None:
    """docs/online.md's recipe ("Without Python"), in numpy from the JSON alone, gives the
    network's input exactly."""
    predictor = Predictor.from_run("cutting", "c1", 0, checkout)
    _, meta = exported["c1"]
    spec = json.loads(meta.read_text())
    trial = read_trial(trial_folder(real_data, "06_05/01"), "06_05/01", predictor.layout)
    m, rows = spec["block_size"], trial.features
    previous, block = rows[10 * m - m : 10 * m], rows[10 * m : 11 * m]  # relative block 9
    relative = block.copy()
    relative[:, spec["relative_rows"]] -= previous[-1, spec["relative_rows"]]
    scaled = relative * np.array(spec["scaler"]["scale"]) + np.array(spec["scaler"]["offset"])
    n = spec["colormap"]["n_colors"]
    index = scaled.T * n
    index[index == n] = n - 1
    index = np.where(index < 0, n, np.where(index >= n, n + 1, index.astype(int)))
    image = np.asarray(spec["colormap"]["rgb"], dtype=np.float32)[index].transpose(2, 0, 1)
    expected = predictor.images(relative_blocks(rows, m, predictor.layout.relative_rows))[9]
    np.testing.assert_array_equal(image, expected)


def trial_images(predictor: Predictor, real_data: Path, trial: str) -> torch.Tensor:
    """The network images of every block of a real trial, as the predictor draws them."""
    rows = read_trial(trial_folder(real_data, trial), trial, predictor.layout).features
    return torch.from_numpy(predictor.images(relative_blocks(
        rows, predictor.trained.block_size, predictor.layout.relative_rows)))


def test_predict_offers_hirescam_beside_the_papers_grad_cam(checkout: Path,
                                                            real_data: Path) -> None:
    predictor = Predictor.from_run("cutting", "c1", 0, checkout, ("paper", "hirescam"))
    _, table = predictor.predict_trial(trial_folder(real_data, "06_05/01"), "06_05/01")
    assert list(table.columns)[6:] == ["paper_row", "paper", "hirescam_row", "hirescam",
                                       "label"]
    names = predictor.layout.block_names
    assert set(table["hirescam"]) <= {*names, "none"}
    # each block's HiResCAM row is its own map's (the first block, by the library's function)
    x = trial_images(predictor, real_data, "06_05/01")[:1]
    first = main_feature(gradcam_maps(predictor.trained.model, x, method="hirescam"))[0]
    assert table["hirescam_row"].iloc[0] == first


def test_predict_offers_row_occlusion_with_the_runs_neutral_image(checkout: Path,
                                                                   real_data: Path) -> None:
    predictor = Predictor.from_run("cutting", "c1", 0, checkout, ("hirescam", "occlusion"))
    _, table = predictor.predict_trial(trial_folder(real_data, "06_05/01"), "06_05/01")
    assert list(table.columns)[6:] == ["hirescam_row", "hirescam", "occlusion_row", "occlusion",
                                       "label"]
    x = trial_images(predictor, real_data, "06_05/01")
    # one block at a time, as the predictor evaluates them (a batch rounds differently)
    drops = np.concatenate([occlusion_rows(predictor.trained.model, x[i : i + 1], None,
                                           predictor.trained.neutral) for i in range(len(x))])
    expected = np.where(drops.max(axis=1) > 0, drops.argmax(axis=1), -1)
    np.testing.assert_array_equal(table["occlusion_row"].to_numpy(), expected)
    # without the pipeline's images a run has no neutral image, and occlusion says so
    files = run_files(checkout, "cutting", "c1", 0)
    bare = load_trained(dataclasses.replace(files, images=None, labels=None))
    assert bare.neutral is None
    with pytest.raises(ConfigError, match=(
            r"^occlusion needs run c1-s0's neutral image, the mean of its training images: "
            r"name the run by --dataset, --model and --seed in the pipeline checkout whose "
            r"encode and label outputs it was trained on$")):
        Predictor(bare, ("paper", "occlusion"))


def test_cli_writes_the_table_and_the_timeline(checkout: Path, real_data: Path,
                                               tmp_path: Path) -> None:
    out = tmp_path / "predictions"
    predict_main(["--dataset", "cutting", "--model", "c1", "--seed", "0", "--root",
                  str(checkout), "--trial", str(trial_folder(real_data, "06_05/01")),
                  "--out", str(out)])
    assert sorted(p.name for p in out.iterdir()) == ["06_05_01.csv", "06_05_01.parquet",
                                                      "06_05_01.png"]
    table = pd.read_csv(out / "06_05_01.csv")
    assert len(table) == 85 and table.equals(pd.read_parquet(out / "06_05_01.parquet")
                                             .astype(table.dtypes.to_dict()))
