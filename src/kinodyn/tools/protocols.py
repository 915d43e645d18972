"""Which honest protocol to use: the training protocols of ``train.selection`` side by side on
the real data (``kinodyn protocols``).

Runs the data stages in-process into a temporary folder (the pipeline's own stage functions),
trains the chosen models once per seed and protocol (vectorised ensembles, as the train stage
does) and prints the seed-mean test F1 per class of each, with Table I beside it. Writes
``reports/protocols.json``. The honest protocols are ``validation``, ``last`` and ``refit``;
``test`` (the authors') is measured to show how much choosing on the test set adds.
"""

from __future__ import annotations

import dataclasses
import logging
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

from kinodyn.config import compose_params
from kinodyn.evaluation import f1_per_class, seed_summary
from kinodyn.explain.maps import expected_identity, load_model
from kinodyn.failures import ArgumentParser
from kinodyn.learn.experiment import (
    RunSpec,
    ensembles,
    run_specs,
    side_inputs,
    side_labels,
    train_ensemble_runs,
)
from kinodyn.learn.training import predict_logits
from kinodyn.names.protocols import PROTOCOLS
from kinodyn.pipeline.artifacts import read_npz, read_parquet, write_json
from kinodyn.pipeline.params import Params, read_params

logger = logging.getLogger("kinodyn.protocols")


def prepare_data(params: Params, folder: Path) -> tuple[Path, Path]:
    """The ingest, scale, encode and label stages into ``folder``; (images, labels) paths."""
    from stages import encode, ingest, label, scale

    ingest.main(params, folder / "rows.parquet", folder / "trials.parquet",
                folder / "splits.json")
    scale.main(params, folder / "rows.parquet", folder / "splits.json", folder / "scalers.json")
    encode.main(params, folder / "rows.parquet", folder / "splits.json", folder / "scalers.json",
                folder / "images")
    label.main(params, folder / "rows.parquet", folder / "splits.json", folder / "labels.parquet")
    return folder / "images", folder / "labels.parquet"


def test_f1(spec: RunSpec, checkpoint: Path, images: Path, labels_path: Path) -> tuple[float,
                                                                                     float]:
    """Test F1 of class 0 and 1 of one trained run."""
    frames = read_npz(images / f"{spec.split}.npz", ("test_images",))["test_images"]
    labels = read_parquet(labels_path)
    model, _ = load_model(checkpoint, expected_identity(spec, int(frames.shape[3]), images,
                                                        labels))
    test = side_inputs(frames, side_labels(labels, spec.split, "test"), spec.architecture)
    predicted = predict_logits(model, torch.from_numpy(test.x)).argmax(1).numpy()
    return f1_per_class(test.y, predicted)


def _summary(per_seed: list[tuple[float, float]]) -> dict[str, Any]:
    summary = {}
    for klass in (0, 1):
        values = [scores[klass] for scores in per_seed]
        mean, std = seed_summary(values)
        summary[f"test_f1_{klass}"] = {"mean": mean, "std": std, "per_seed": values}
    return summary


def measure(params: Params, protocols: list[str], folder: Path) -> dict[str, Any]:
    """Per protocol and model: per-seed test F1, seed mean and std per class, seconds."""
    images, labels_path = prepare_data(params, folder)
    labels = read_parquet(labels_path)
    results: dict[str, Any] = {}
    for protocol in protocols:
        specs = [dataclasses.replace(s, selection=protocol) for s in run_specs(params)]
        started = time.perf_counter()
        scores: dict[str, list[tuple[float, float]]] = {}
        for group in ensembles(specs, 1):
            paths = [folder / "models" / protocol / f"{s.run_id}.safetensors" for s in group]
            train_ensemble_runs(group, images, labels, paths)
            for spec, path in zip(group, paths, strict=True):
                scores.setdefault(spec.model, []).append(test_f1(spec, path, images,
                                                                 labels_path))
        results[protocol] = {"seconds": time.perf_counter() - started,
                             "models": {model: _summary(per_seed)
                                        for model, per_seed in scores.items()}}
        logger.info("%s: %s (%.0f s)", protocol, "; ".join(
            f"{m} {v['test_f1_0']['mean']:.3f} / {v['test_f1_1']['mean']:.3f}"
            for m, v in results[protocol]["models"].items()), results[protocol]["seconds"])
    return results


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn protocols",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--protocols", nargs="+", default=list(PROTOCOLS), choices=PROTOCOLS)
    parser.add_argument("overrides", nargs="*", default=["+experiment=table1"],
                        help="Hydra overrides of the composition (default: "
                        "+experiment=table1)")
    parser.add_argument("--out", type=Path, default=Path("reports/protocols.json"))
    arguments = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s %(message)s")
    torch.set_num_threads(1)
    params = read_params(compose_params(Path("conf"), arguments.overrides))
    with tempfile.TemporaryDirectory() as folder:
        results = measure(params, arguments.protocols, Path(folder))
    paper = params.aggregate.paper_f1 if params.aggregate else {}
    write_json(arguments.out, {"overrides": arguments.overrides, "protocols": results,
                               "paper_test_f1": {m: list(v["test"]) for m, v in paper.items()
                                                 if "test" in v}})
    for protocol, entry in results.items():
        for model, scores in entry["models"].items():
            reference = paper.get(model, {}).get("test")
            logger.info("%-10s %-6s test F1 %.3f ± %.3f / %.3f ± %.3f%s", protocol, model,
                        scores["test_f1_0"]["mean"], scores["test_f1_0"]["std"],
                        scores["test_f1_1"]["mean"], scores["test_f1_1"]["std"],
                        f"  (Table I {reference[0]:.2f} / {reference[1]:.2f})"
                        if reference else "")
    return 0
