"""Parameters are checked before any compute: each bad value gives one clear line."""

from __future__ import annotations

import copy
import os
import subprocess
import sys

import pytest
import yaml
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.errors import ConfigError
from kinodyn.pipeline.params import load_params, read_params, validate_params

PARAMS = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])


def with_value(dotted: str, value: object) -> dict:
    params = copy.deepcopy(PARAMS)
    node = params
    *parents, leaf = dotted.split(".")
    for key in parents:
        node = node[key]
    node[leaf] = value
    return params


def test_committed_params_are_valid():
    validate_params(PARAMS)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("encode.colormap", "nope", "encode.colormap: unknown colormap 'nope'"),
    ("encode.block_size", 6, "encode.block_size must be an integer >= 7"),
    ("encode.block_size", "10", "encode.block_size must be an integer >= 7"),
    ("label.horizon", 0, "label.horizon must be an integer >= 1, got 0"),
    ("label.heldout_horizon", 1.5, "label.heldout_horizon must be an integer >= 1, got 1.5"),
    ("label.feature", "w", "label.feature must be one of dataset.features' names (p_x, p_y, "
     "p_z, F_x, F_y, F_z, u_x, u_y, u_z), got 'w'"),
    ("label.threshold", -1e-5, "label.threshold must be a number >= 0"),
    ("dataset.name", "my data",
     "dataset.name must be a letter or digit followed by letters, digits, _ or - (it names "
     "reports/<name>/), got 'my data'"),
    ("dataset.features", [], "dataset.features lists no feature"),
    # one name twice, composed and decomposed (é, e + U+0301): they look the same
    ("dataset.objects", ["zucchini", "c\u00e9leri", "ce\u0301leri"], "dataset.objects must be a "
     "list of distinct names ([] for a dataset without leave-one-object-out folds)"),
    ("dataset.features", [{"name": "p_x"}], "dataset.features[0]: missing keys ['file', "
     "'column', 'group', 'relative', 'symbol'], unknown keys []"),
    ("models.clstm.precision", "float16", "models.clstm.precision must be one of float32, "
     "bfloat16, got 'float16'"),
    ("models.c1.architecture", "resnet", "models.c1.architecture must be one of eventnet_c"),
    ("models.c1.split", "loo_apple", "models.c1.split must be one of random, zucchini_out"),
    ("models.c2.learning_rate", 0, "models.c2.learning_rate must be a number > 0, got 0"),
    ("models.clstm.epochs", 0, "models.clstm.epochs must be an integer >= 1, got 0"),
    ("train.seeds", [], "train.seeds must be a non-empty list of integers >= 0, got []"),
    ("train.selection", "best", "train.selection must be one of validation, last, refit, test, "
                                    "got 'best'"),
    ("train.validation_fraction", 1.0, "train.validation_fraction must be in (0, 1), got 1.0"),
    ("gradcam.methods", ["guided"], "gradcam.methods must be a list of names from paper, "
     "hirescam, released, got ['guided']"),
    ("gradcam.methods", ["paper", "paper"], "gradcam.methods must be a non-empty list of "
     "distinct names from paper, hirescam, released, got ['paper', 'paper']"),
    ("gradcam.methods", [], "gradcam.methods must be a non-empty list of distinct names"),
    ("explain_benchmark.planted.width", 9, "explain_benchmark.planted.start + width must be "
     "<= encode.block_size (10), got 3 + 9"),
    ("explain_benchmark.planted.edge_width", 3, "explain_benchmark.planted.edge_start + "
     "edge_width must be <= encode.block_size (10), got 8 + 3"),
    ("explain_benchmark.shortcut.min_accuracy_drop", 1.5, "explain_benchmark.shortcut."
     "min_accuracy_drop must be in [0, 1], got 1.5"),
    ("explain_benchmark.shortcut.agreement", 0.4, "explain_benchmark.shortcut.agreement must "
     "be in [0.5, 1], got 0.4"),
    ("explain_benchmark.test_trials", 6, "explain_benchmark.test_trials must be below "
     "explain_benchmark.n_trials (6), got 6"),
    ("explain_benchmark.methods", ["lime"], "explain_benchmark.methods must be a list of names "
     "from paper, hirescam, released, integrated_gradients, occlusion, random, got ['lime']"),
    ("aggregate.threshold", 1.5, "aggregate.threshold must be in [0, 1], got 1.5"),
    ("diff.tolerance", -0.1, "diff.tolerance must be a number >= 0, got -0.1"),
    ("simulation.n_trials", 2, "simulation.n_trials must be an integer >= 3, got 2"),
    ("simulation.command_delay_s", 0.003, "simulation.command_delay_s must be a multiple of "
     "0.005 s (one controller tick) >= 0, got 0.003"),
    ("simulation.kp", 0, "simulation.kp must be a number > 0, got 0"),
    ("simulation.force_noise_n", [0.01, 0.05], "simulation.force_noise_n must be a list of "
     "three numbers (x, y, z), each >= 0, got [0.01, 0.05]"),
    ("simulation.force_noise_slope", [-1.7, 0.5, -2.0], "simulation.force_noise_slope must be "
     "a list of three numbers (x, y, z), each <= 0, got [-1.7, 0.5, -2.0]"),
    ("simulation.row_period_s", [0.005, 0.004], "simulation.row_period_s must be a list of two "
     "numbers [low, high], low <= high, each > 0, got [0.005, 0.004]"),
    ("simulation.tick_clock_s", 0.0025, "simulation.tick_clock_s must be a multiple of 0.001 s "
     "> 0, got 0.0025"),
    ("simulation.missed_tick", 1.0, "simulation.missed_tick must be in [0, 1), got 1.0"),
])
def test_bad_value_is_one_clear_line(key, value, message):
    with pytest.raises(ConfigError) as caught:
        validate_params(with_value(key, value))
    assert str(caught.value).startswith(message)
    assert "\n" not in str(caught.value)


def test_missing_key_says_to_compose():
    params = copy.deepcopy(PARAMS)
    del params["label"]["horizon"]
    with pytest.raises(ConfigError, match="label.horizon: missing from params.yaml"):
        validate_params(params)


def test_a_stage_refuses_bad_params_before_reading_data(tmp_path):
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(with_value("encode.colormap", "nope")))
    result = subprocess.run(
        [sys.executable, "-m", "stages.scale", "--rows", "missing.parquet", "--splits",
         "missing.json", "--out", "out.json"], cwd=tmp_path, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(PROJECT_ROOT)})
    assert result.returncode == 1
    assert "encode.colormap: unknown colormap 'nope'" in result.stderr
    assert "missing.parquet" not in result.stderr and "Traceback" not in result.stderr


def test_load_params_validates(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(with_value("label.horizon", -2)))
    with pytest.raises(ConfigError, match="label.horizon"):
        load_params(path)
    assert load_params(path, validate=False)["label"]["horizon"] == -2


def test_object_names_are_read_in_nfc_form():
    # "céleri" typed decomposed (e + U+0301) in both places: one name, kept composed, so the
    # fold's name, its split loo_céleri and the descriptions' objects agree
    decomposed, composed = "ce\u0301leri", "c\u00e9leri"
    params = with_value("dataset.objects", ["zucchini", "potato", "carrot", decomposed])
    params["dataset"]["unknown_object_fold"] = decomposed
    dataset = read_params(params).dataset
    assert (dataset.objects, dataset.unknown_object_fold) == (
        ("zucchini", "potato", "carrot", composed), composed)
    assert f"loo_{composed}" in dataset.splits
