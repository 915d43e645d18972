"""Every stage stops on a corrupt input with one line naming the file and what is wrong.

The data stages run in-process on a small hand-made dataset; the model stages get an untrained
(but well-formed) checkpoint. Each test then spoils one input of one stage: bytes that are no
such file, a truncated file, a missing file, a checkpoint whose tensors fit no model.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import PROJECT_ROOT
from rawfactory import minimal_trials, write_dataset

from kinodyn.config import compose_params
from kinodyn.errors import KinodynError
from kinodyn.explain.maps import expected_identity
from kinodyn.learn.checkpoints import load_checkpoint, save_checkpoint
from kinodyn.learn.experiment import RunSpec, run_specs
from kinodyn.learn.training import seeded_model
from kinodyn.pipeline.artifacts import read_npz, read_parquet, write_json, write_npz, write_tsv
from kinodyn.pipeline.params import Params, read_params
from stages import aggregate, encode, gradcam, label, scale, train, trust


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Params, Path]:
    """Params of one model (c1, seed 0) and a folder with every stage's well-formed inputs."""
    root = tmp_path_factory.mktemp("corrupt")
    raw_dir = write_dataset(root / "raw", minimal_trials(n_rows=60))
    composed = compose_params(PROJECT_ROOT / "conf", ["dataset=cutting"])
    composed["dataset"].update(raw_dir=str(raw_dir),
                               descriptions=str(root / "raw" / "dataset_descriptions.csv"))
    composed["models"] = {"c1": composed["models"]["c1"]}
    composed["train"].update(seeds=[0], workers=1)
    composed["trust"].update(models=["c1"], reduction_reference="c1", reduced=[])
    # too few blocks for a transition figure: the report shows scores and training curves
    composed["aggregate"].update(compared=[], heldout=[])
    params = read_params(composed)
    out = root / "good"
    from stages import ingest
    ingest.main(params, out / "rows.parquet", out / "trials.parquet", out / "splits.json")
    scale.main(params, out / "rows.parquet", out / "splits.json", out / "scalers.json")
    encode.main(params, out / "rows.parquet", out / "splits.json", out / "scalers.json",
                out / "images")
    label.main(params, out / "rows.parquet", out / "splits.json", out / "labels.parquet")
    (spec,) = run_specs(params)
    model = seeded_model(spec.architecture, 9, 10, seed=0)
    save_checkpoint(spec.run.checkpoint(out / "models"), model.state_dict(),
                    identity(spec, out))
    write_tsv(spec.run.curve(out / "curves"),
              [{"epoch": 1, "train_loss": 0.5, "val_loss": 0.5, "val_macro_f1": 0.5,
                "selected": 1}])
    gradcam.main(params, out / "images", out / "labels.parquet", out / "models",
                 out / "explanations")
    (out / "trust.json").write_text('{"models": {}}\n')
    write_json(out / "explain_benchmark.json", BENCHMARK)
    return params, out


def garbage(path: Path) -> str:
    path.write_bytes(b"this is not the file you are looking for\n")
    return "not a"


def truncated(path: Path) -> str:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    return "not a"


def missing(path: Path) -> str:
    path.unlink()
    return "cannot be read"


def without(array: str) -> Callable[[Path], str]:
    """A spoiler that rewrites an npz file without ``array``."""
    def spoil(path: Path) -> str:
        arrays = read_npz(path)
        assert array in arrays
        write_npz(path, {k: v for k, v in arrays.items() if k != array})
        return f"no array {array} in this npz file"
    spoil.__name__ = f"without_{array}"
    return spoil


def foreign_table(path: Path) -> str:
    path.write_text("epoch\tloss\n1\t0.5\n")
    return "not a training curve (no column train_loss, val_macro_f1, selected)"


def identity(spec: RunSpec, out: Path) -> dict[str, str | int]:
    """The metadata the train stage writes for ``spec`` trained on ``out``'s images and labels
    (kinodyn.learn.identity)."""
    return expected_identity(spec, 10, out / "images",
                             read_parquet(out / "labels.parquet")).metadata()


def misfit_checkpoint(path: Path) -> str:
    # a well-formed safetensors file of run c1-s0, but of a model with 11 feature rows, not 9
    metadata = load_checkpoint(path)[1]
    save_checkpoint(path, seeded_model("eventnet_c", 11, 10, seed=0).state_dict(), metadata)
    return "the tensors do not fit a eventnet_c model"


def no_metadata_checkpoint(path: Path) -> str:
    save_checkpoint(path, seeded_model("eventnet_c", 9, 10, seed=0).state_dict(), {})
    return "not a model file of this pipeline's train stage (its metadata has no run, seed,"


CHECKPOINT = "models/c1-s0.safetensors"
#: A stage explain_benchmark result of two methods and one seed (its shape, not its numbers,
#: matters here).
_BOUNDS = {"chance": dict.fromkeys(("top_row_precision", "aup", "aur", "row_agreement",
                                    "detection_rate"), 0.1),
           "ceiling": dict.fromkeys(("top_row_precision", "aup", "aur", "row_agreement",
                                     "detection_rate"), 1.0)}
BENCHMARK = {
    "seeds": [0], "n_rows": 9,
    "tasks": {**{name: {"row": "F_y", "window": [3, 7], "pattern": "zigzag", **_BOUNDS,
                        "seeds": [{"seed": 0, "test_accuracy": 1.0, "n_test": 10,
                                   "n_explained": 10,
                                   "methods": {m: {"top_row_precision": 0.5, "aup": 0.1,
                                                   "aur": 0.5, "row_agreement": 0.5}
                                               for m in ("paper", "random")}}]}
                 for name in ("zigzag", "edge", "offset")},
              "shortcut": {"marker_row": 9, "agreement": 0.95, "min_accuracy_drop": 0.1,
                           **_BOUNDS, "seeds": [
                               {"seed": 0, "test_accuracy_marker_as_train": 0.9,
                                "test_accuracy_marker_random": 0.7, "accuracy_drop": 0.2,
                                "relies": True, "reference_detection_rate": 0.3,
                                "methods": {m: {"detection_rate": 0.1, "row_agreement": 0.5}
                                            for m in ("paper", "random")}}]}},
    "standard": {"task": "zigzag", "n_samples": 2, "seeds": []}}
IMAGES = "images/random.npz"


def call(stage: str, params: Params, d: Path) -> None:
    """Run ``stage``'s main on the inputs in ``d`` (outputs in ``d``/out)."""
    runs: dict[str, Callable[[], None]] = {
        "scale": lambda: scale.main(params, d / "rows.parquet", d / "splits.json",
                                    d / "out" / "scalers.json"),
        "encode": lambda: encode.main(params, d / "rows.parquet", d / "splits.json",
                                      d / "scalers.json", d / "out" / "images"),
        "label": lambda: label.main(params, d / "rows.parquet", d / "splits.json",
                                    d / "out" / "labels.parquet"),
        "train": lambda: train.main(params, d / "images", d / "labels.parquet",
                                    d / "out" / "models", d / "out" / "curves",
                                    d / "out" / "live"),
        "gradcam": lambda: gradcam.main(params, d / "images", d / "labels.parquet",
                                        d / "models", d / "out" / "explanations"),
        "trust": lambda: trust.main(params, d / "images", d / "labels.parquet", d / "models",
                                    d / "out" / "trust.json"),
        "aggregate": lambda: aggregate.main(params, d / "images", d / "explanations",
                                            d / "trust.json", d / "explain_benchmark.json",
                                            d / "curves", d / "rows.parquet",
                                            d / "splits.json", d / "scalers.json",
                                            d / "labels.parquet", d / "out" / "report",
                                            d / "out" / "report" / "metrics.json",
                                            d / "out" / "report" / "provenance.json"),
    }
    runs[stage]()


CASES = [
    ("scale", "rows.parquet", garbage), ("scale", "rows.parquet", truncated),
    ("scale", "splits.json", garbage), ("scale", "splits.json", missing),
    ("encode", "rows.parquet", garbage), ("encode", "scalers.json", garbage),
    ("encode", "splits.json", truncated),
    ("label", "rows.parquet", missing), ("label", "splits.json", garbage),
    ("train", IMAGES, garbage), ("train", IMAGES, truncated), ("train", IMAGES, missing),
    ("train", "labels.parquet", garbage),
    ("gradcam", CHECKPOINT, garbage), ("gradcam", CHECKPOINT, truncated),
    ("gradcam", CHECKPOINT, missing), ("gradcam", CHECKPOINT, misfit_checkpoint),
    ("gradcam", CHECKPOINT, no_metadata_checkpoint),
    ("gradcam", IMAGES, garbage), ("gradcam", IMAGES, truncated),
    ("gradcam", "labels.parquet", truncated),
    ("trust", CHECKPOINT, garbage), ("trust", CHECKPOINT, truncated),
    ("trust", CHECKPOINT, misfit_checkpoint), ("trust", IMAGES, garbage),
    ("trust", "labels.parquet", garbage),
    ("aggregate", "explanations/c1-s0.npz", garbage),
    ("aggregate", "explanations/c1-s0.npz", truncated), ("aggregate", IMAGES, garbage),
    ("aggregate", "explanations/c1-s0.npz", without("test_raw_map")),
    ("aggregate", IMAGES, without("test_visual")),
    ("gradcam", IMAGES, without("train_images")), ("trust", IMAGES, without("test_images")),
    ("train", IMAGES, without("train_images")),
    ("aggregate", "trust.json", garbage), ("aggregate", "trust.json", missing),
    ("aggregate", "explain_benchmark.json", garbage),
    ("aggregate", "explain_benchmark.json", missing),
    ("aggregate", "curves/c1-s0.tsv", foreign_table), ("aggregate", "curves/c1-s0.tsv", missing),
]


def test_the_good_inputs_pass_every_stage(built: tuple[Params, Path], tmp_path: Path) -> None:
    params, good = built
    inputs = tmp_path / "in"
    shutil.copytree(good, inputs)
    for stage in ("scale", "encode", "label", "gradcam", "aggregate"):
        call(stage, params, inputs)
    assert (inputs / "out" / "report" / "report.md").is_file()
    # nothing but the report folder: no staging folder, no temporary file beside it
    assert sorted(p.name for p in (inputs / "out").iterdir()) == [
        "explanations", "images", "labels.parquet", "report", "scalers.json"]
    # gradcam.methods [paper, hirescam]: raw_map is the paper's, raw_map_hirescam beside it
    arrays = read_npz(inputs / "out" / "explanations" / "c1-s0.npz")
    assert {"test_raw_map", "test_raw_map_hirescam", "train_raw_map_hirescam"} <= set(arrays)
    assert "test_raw_map_paper" not in arrays
    assert arrays["test_raw_map_hirescam"].shape == arrays["test_raw_map"].shape


@pytest.mark.parametrize(("stage", "name", "spoil"), CASES,
                         ids=[f"{s}-{n}-{f.__name__}" for s, n, f in CASES])
def test_a_corrupt_input_is_one_line_naming_the_file(
    built: tuple[Params, Path], tmp_path: Path, stage: str, name: str,
    spoil: Callable[[Path], str],
) -> None:
    params, good = built
    inputs = tmp_path / "in"
    shutil.copytree(good, inputs)
    reason = spoil(inputs / name)
    with pytest.raises(KinodynError) as caught:
        call(stage, params, inputs)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{inputs / name}: ")
    assert reason in message
