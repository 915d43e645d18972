"""What the predictor refuses, on synthetic trials and an untrained EventNetC (the checks look
at the values, not the weights): ingest's plausibility rule on a trial folder and a stream,
a message delivered twice, a row that is not a mapping, a trial or stream too short."""

from __future__ import annotations

import logging
import shutil
import warnings
from pathlib import Path

import pytest
import yaml
from conftest import PROJECT_ROOT
from rawfactory import (
    DT_NS,
    SEQ_START,
    STAMP_LAG_NS,
    T0_NS,
    data_line,
    descriptions_path,
    minimal_trials,
    set_cell,
    write_dataset,
    write_trial,
)

from kinodyn.config import compose_params
from kinodyn.data.blocks import relative_blocks
from kinodyn.data.encoding import color_table
from kinodyn.data.ingest import Trial, ingest, read_trial
from kinodyn.data.scaling import fit_minmax
from kinodyn.errors import RawDataError
from kinodyn.learn.training import seeded_model
from kinodyn.online.cli import main as predict_main
from kinodyn.online.export import quiet_exporter
from kinodyn.online.predictor import BlockResult, Predictor
from kinodyn.online.run import TrainedRun
from kinodyn.pipeline.params import read_params

N_ROWS = 40  # block size 10: raw block 0 anchors, relative blocks 0, 1, 2 (rows 10-39)
F_Y = "field.wrench.force.y"
#: the scaler's training rows are the default trial's relative rows 10-39: F_y = 1 + 0.5 i
#: spans [6, 20.5] (half range 7.25 around 13.25); F_x is 0 throughout (zero spread)
SCALER = "of run test-s0's training rows (its scaler)"


def stamp(row: int) -> int:
    """field.header.stamp of ``row`` of positions.txt (rawfactory's timing)."""
    return T0_NS + row * DT_NS - STAMP_LAG_NS


@pytest.fixture(scope="module")
def predictor(tmp_path_factory: pytest.TempPathFactory) -> Predictor:
    params = read_params(compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"]))
    layout, m = params.dataset.layout, params.encode.block_size
    trial = read_trial(write_trial(tmp_path_factory.mktemp("train") / "06_05/01", N_ROWS),
                       "06_05/01", layout)
    relative = relative_blocks(trial.features, m, layout.relative_rows).reshape(-1, len(layout))
    model = seeded_model("eventnet_c", len(layout), m, seed=0).eval()
    return Predictor(TrainedRun(model, "eventnet_c", "random", "test-s0",
                                fit_minmax(relative, layout.block_names),
                                color_table(params.encode.colormap), params))


def rows(predictor: Predictor, trial: Trial) -> list[dict[str, object]]:
    """The trial's rows as a stream delivers them."""
    return [{"seq": int(trial.seq[i]), "stamp_ns": int(trial.stamp_ns[i]),
             **dict(zip(predictor.layout.names, trial.features[i].tolist(), strict=True))}
            for i in range(len(trial.seq))]


def clean_rows(predictor: Predictor, tmp_path: Path) -> list[dict[str, object]]:
    return rows(predictor, read_trial(write_trial(tmp_path / "06_05/02", N_ROWS), "06_05/02",
                                      predictor.layout))


def pushed(predictor: Predictor, stream: list[object]) -> list[BlockResult]:
    predictor.reset("stream")
    return [r for r in (predictor.push(row) for row in stream) if r is not None]  # type: ignore[arg-type]


def test_a_wild_force_is_refused_at_the_same_line_by_ingest_and_by_predict(
        predictor: Predictor, tmp_path: Path) -> None:
    raw_dir = write_dataset(tmp_path, minimal_trials(n_rows=400))  # ingest: over 1000 rows
    for path in raw_dir.glob("*/12_05/01/forces.txt"):
        set_cell(path, data_line(25), F_Y, "1e30")
    with pytest.raises(RawDataError) as by_ingest:
        ingest(raw_dir, descriptions_path(tmp_path), ("zucchini", "potato", "carrot"),
               "zucchini", layout=predictor.layout)
    with pytest.raises(RawDataError) as by_predict:
        predictor.predict_trial(raw_dir / "test" / "12_05/01", "12_05/01")
    for caught in (by_ingest, by_predict):
        assert (caught.value.trial, caught.value.file, caught.value.line,
                caught.value.column) == ("12_05/01", "forces.txt", 27, F_Y)
    assert str(by_predict.value) == (
        f"trial 12_05/01, forces.txt, line 27, column '{F_Y}': implausible F_y value 1e+30: "
        f"more than 1000 x the half range (7.25) from the midrange (13.25) {SCALER}; set "
        "dataset.features[4].bounds if it is real")


def test_a_wild_force_in_a_stream_names_the_message_and_the_stream_goes_on(
        predictor: Predictor, tmp_path: Path) -> None:
    stream = clean_rows(predictor, tmp_path)
    predictor.reset("stream")
    for row in stream[:25]:
        predictor.push(row)
    with pytest.raises(RawDataError) as caught:
        predictor.push({**stream[25], "F_y": 1e30})
    assert str(caught.value) == (
        f"trial stream, forces.txt, line 27, column '{F_Y}': message seq {SEQ_START + 25}, "
        f"stamp {stamp(25)}: implausible F_y value 1e+30: more than 1000 x the half range "
        f"(7.25) from the midrange (13.25) {SCALER}; set dataset.features[4].bounds if it is "
        "real")
    results = [predictor.push(row) for row in stream[26:]]  # 25 + 14 rows accepted
    assert [r.block for r in results if r is not None] == [1]


def test_a_glitch_in_a_feature_of_zero_spread_is_bounded_by_its_groups_spread(
        predictor: Predictor, tmp_path: Path) -> None:
    # F_x is 0 in every training row: its group's largest half range, F_y's 7.25, bounds it
    stream = clean_rows(predictor, tmp_path)
    assert len(pushed(predictor, [*stream[:12], {**stream[12], "F_x": 7000.0},
                                  *stream[13:]])) == 3
    with pytest.raises(RawDataError) as caught:
        pushed(predictor, [*stream[:12], {**stream[12], "F_x": 1e300}])
    assert str(caught.value).endswith(
        f"line 14, column 'field.wrench.force.x': message seq {SEQ_START + 12}, stamp "
        f"{stamp(12)}: implausible F_x value 1e+300: more than 1000 x the largest spread of its "
        f"group 'force' (7.25; its own is 0) from the midrange (0) {SCALER}; set "
        "dataset.features[3].bounds if it is real")


def test_a_position_glitch_is_its_step_and_the_next_row_steps_from_the_last_accepted(
        predictor: Predictor, tmp_path: Path) -> None:
    # p_z = 0.2 - 0.001 i: a step of -0.001; in training dp_z spans [-0.01, -0.001]
    stream = clean_rows(predictor, tmp_path)
    predictor.reset("stream")
    for row in stream[:20]:
        predictor.push(row)
    with pytest.raises(RawDataError) as caught:
        predictor.push({**stream[20], "p_z": 1e6})
    assert (caught.value.file, caught.value.line, caught.value.column) == (
        "positions.txt", 22, "field.vector.z")
    assert "implausible p_z value 999999.819: more than 1000 x the half range (0.0045)" in str(
        caught.value)
    assert [r for r in (predictor.push(row) for row in stream[21:]) if r is not None]


def test_a_message_delivered_twice_is_dropped_with_a_warning(
        predictor: Predictor, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    stream = clean_rows(predictor, tmp_path)
    with caplog.at_level(logging.WARNING, logger="kinodyn.online.stream"):
        twice = pushed(predictor, [*stream[:13], stream[12], *stream[13:]])
    assert twice == pushed(predictor, stream)  # no block shifted by the repeated row
    assert len(twice) == 3
    assert caplog.messages == [
        f"trial stream: line 15 repeats the last accepted message (seq {SEQ_START + 12}, stamp "
        f"{stamp(12)}): delivered twice, dropped"]


@pytest.mark.parametrize("row", [None, 3.5, ["seq", 1]])
def test_a_row_that_is_not_a_mapping_is_one_line_and_the_stream_goes_on(
        predictor: Predictor, tmp_path: Path, row: object) -> None:
    stream = clean_rows(predictor, tmp_path)
    predictor.reset("stream")
    predictor.push(stream[0])
    with pytest.raises(RawDataError) as caught:
        predictor.push(row)  # type: ignore[arg-type]
    assert str(caught.value) == (
        f"trial stream, positions.txt, line 3: the row is {type(row).__name__}, not a mapping "
        "of seq, stamp_ns and the feature names")
    assert len([r for r in (predictor.push(r) for r in stream[1:]) if r is not None]) == 3


def test_a_trial_or_stream_shorter_than_a_first_prediction_is_one_line(
        predictor: Predictor, tmp_path: Path) -> None:
    with pytest.raises(RawDataError) as caught:
        predictor.predict_trial(write_trial(tmp_path / "06_05/03", 15), "06_05/03")
    assert str(caught.value) == (
        "trial 06_05/03, positions.txt: 15 rows, fewer than the 20 of a first prediction "
        "(block size 10: raw block 0 only anchors the positions)")
    results = pushed(predictor, clean_rows(predictor, tmp_path)[:19])
    with pytest.raises(RawDataError) as caught:
        predictor.table(results)
    assert str(caught.value) == (
        "trial stream, positions.txt: no block completed: 19 rows, fewer than the 20 of a "
        "first prediction (block size 10: raw block 0 only anchors the positions)")
    assert predictor.table(pushed(predictor, clean_rows(predictor, tmp_path)))[
        "block"].tolist() == [0, 1, 2]


def test_the_exporters_chatter_is_quiet_and_its_errors_are_not(
        caplog: pytest.LogCaptureFixture, recwarn: pytest.WarningsRecorder) -> None:
    # what one real export printed (about 17 lines; tests/test_online.py checks a real export)
    with caplog.at_level(logging.DEBUG), quiet_exporter():
        logging.getLogger("torch.onnx._internal.exporter._registration").warning(
            "torchvision is not installed. Skipping torchvision::nms")
        logging.getLogger("onnxscript.optimizer._constant_folding").info("Skipping constant")
        logging.getLogger("onnx_ir.passes.common.unused_removal").info("Removed 11 nodes")
        warnings.warn("`isinstance(treespec, LeafSpec)` is deprecated", FutureWarning,
                      stacklevel=1)
        logging.getLogger("onnxscript.rewriter").error("a rewrite failed")
    assert [(r.name, r.levelname, r.getMessage()) for r in caplog.records] == [
        ("onnxscript.rewriter", "ERROR", "a rewrite failed"),
        ("kinodyn.online.export", "DEBUG", "during the export: FutureWarning: "
         "`isinstance(treespec, LeafSpec)` is deprecated")]
    assert [str(w.message) for w in recwarn] == []
    assert logging.getLogger("onnxscript").level == logging.NOTSET  # restored
    with pytest.raises(RuntimeError, match="export failed"), quiet_exporter():
        raise RuntimeError("export failed")


# --- kinodyn predict's errors: what exists and what to run -----------------------------------


@pytest.fixture(scope="module")
def cutting_params() -> str:
    """params.yaml of dataset cutting (models c1, c2, clstm, gen_zucchini, gen_potato,
    gen_carrot)."""
    return yaml.safe_dump(compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"]),
                          allow_unicode=True, sort_keys=False)


def checkout_of(tmp_path: Path, params: str, trained: tuple[str, ...] = ("c1-s0",),
                scalers: bool = True) -> Path:
    """A pipeline checkout of dataset cutting with ``trained`` runs (empty files): only what
    predict looks at before loading a run."""
    root = tmp_path / "checkout"
    (root / "conf" / "dataset").mkdir(parents=True)
    for name in ("cutting", "pushing"):
        (root / "conf" / "dataset" / f"{name}.yaml").write_text("# @package _global_\n")
    shutil.copy(PROJECT_ROOT / "dvc.yaml", root / "dvc.yaml")
    (root / "params.yaml").write_text(params)
    for run in trained:
        (root / "models").mkdir(exist_ok=True)
        (root / "models" / f"{run}.safetensors").write_bytes(b"")
    if scalers:
        (root / "data" / "processed").mkdir(parents=True)
        (root / "data" / "processed" / "scalers.json").write_text("{}")
    return root


def predict_error(argv: list[str], caplog: pytest.LogCaptureFixture) -> str:
    """The one line ``kinodyn predict`` logs for ``argv`` (it returns 1)."""
    with caplog.at_level(logging.ERROR, logger="kinodyn.predict"):
        assert predict_main(argv) == 1
    lines = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(lines) == 1 and "\n" not in lines[0]
    return lines[0]


REPRO = "run `dvc repro train` (or `dvc repro`) first"
MODELS = "c1, c2, clstm, gen_zucchini, gen_potato, gen_carrot"


@pytest.mark.parametrize(("argv", "trained", "scalers", "expected"), [
    (["--dataset", "cuting", "--model", "c1"], ("c1-s0",), True,
     "unknown dataset 'cuting' (did you mean 'cutting'?): the datasets of {root}/conf/dataset "
     "are cutting, pushing"),
    (["--dataset", "cutting", "--model", "pp"], ("c1-s0",), True,
     "unknown model 'pp': the models of {root}/params.yaml (dataset cutting) are " + MODELS
     + "; the runs trained under {root}/models are c1-s0"),
    (["--dataset", "cutting", "--model", "c1x"], (), True,
     "unknown model 'c1x' (did you mean 'c1'?): the models of {root}/params.yaml (dataset "
     "cutting) are " + MODELS + "; no run is trained yet (no {root}/models/*.safetensors): "
     + REPRO),
    (["--dataset", "cutting", "--model", "c2"], ("c1-s0", "c1-s1"), True,
     "{root}/models/c2-s0.safetensors: run c2-s0 is not trained; the runs trained under "
     "{root}/models are c1-s0, c1-s1"),
    (["--dataset", "cutting", "--model", "c1"], (), False,
     "{root}/models/c1-s0.safetensors: run c1-s0 is not trained; " + REPRO),
    (["--dataset", "cutting", "--model", "c1"], ("c1-s0",), False,
     "{root}/data/processed/scalers.json: the fitted scalers are missing; " + REPRO),
])
def test_predict_names_the_datasets_models_and_runs_that_exist(
        tmp_path: Path, caplog: pytest.LogCaptureFixture, one_torch_thread: None,
        cutting_params: str, argv: list[str], trained: tuple[str, ...], scalers: bool,
        expected: str) -> None:
    root = checkout_of(tmp_path, cutting_params, trained, scalers)
    assert predict_error([*argv, "--root", str(root), "--onnx", str(tmp_path / "m.onnx")],
                         caplog) == expected.format(root=root)


def test_predict_names_the_folders_beside_a_missing_trial(
        tmp_path: Path, caplog: pytest.LogCaptureFixture, one_torch_thread: None,
        cutting_params: str) -> None:
    for trial in ("01", "02"):
        (tmp_path / "raw" / "test" / "06_05" / trial).mkdir(parents=True)
    root = checkout_of(tmp_path, cutting_params)
    argv = ["--dataset", "cutting", "--model", "c1", "--root", str(root),
            "--out", str(tmp_path / "out"), "--trial"]
    missing = tmp_path / "raw" / "test" / "06_05" / "09"
    assert predict_error([*argv, str(missing)], caplog) == (
        f"trial 06_05/09, {missing}: trial folder does not exist; the folders under "
        f"{missing.parent} are 01, 02 (a trial is <raw_dir>/<split folder>/<day>/<trial>)")
    caplog.clear()
    deeper = tmp_path / "raw" / "tset" / "06_05" / "01"  # the nearest folder that exists
    assert predict_error([*argv, str(deeper)], caplog) == (
        f"trial 06_05/01, {deeper}: trial folder does not exist; the folders under "
        f"{tmp_path / 'raw'} are test (a trial is <raw_dir>/<split folder>/<day>/<trial>)")
