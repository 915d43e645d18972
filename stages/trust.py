"""Stage trust: sanity checks, second opinions, deletion test and model reduction."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kinodyn.data.features import layout_from_params
from kinodyn.explain.study import analyse_model, json_ready, reduced_network_result
from kinodyn.learn.experiment import RunSpec, run_specs
from kinodyn.pipeline.artifacts import read_npz, read_parquet, write_json
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def analyse_one(spec: RunSpec, images: Path, labels: Path, models: Path,
                settings: dict[str, Any], feature_names: tuple[str, ...]) -> dict[str, Any]:
    return analyse_model(spec, spec.run.checkpoint(models),
                         read_npz(images / f"{spec.split}.npz"), read_parquet(labels), settings,
                         feature_names)


def reduce_one(spec: RunSpec, images: Path, labels: Path, name: str,
               feature_names: tuple[str, ...]) -> dict[str, Any]:
    return reduced_network_result(spec, read_npz(images / f"{spec.split}.npz"),
                                  read_parquet(labels), name, feature_names)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--images", required=True, type=Path)
    parser.add_argument("--labels", required=True, type=Path)
    parser.add_argument("--models", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    settings = params["trust"]
    feature_names = layout_from_params(params["dataset"]["features"]).block_names
    first_seed: dict[str, RunSpec] = {}
    for spec in run_specs(params):
        first_seed.setdefault(spec.model, spec)
    analysed = list(settings["models"])
    reference = settings["reduction_reference"]
    reduced = list(settings["reduced"]) if reference in analysed else []
    # the reduced networks train for as long as their reference: they go first
    jobs = [(reduce_one, (first_seed[reference], args.images, args.labels, name,
                          feature_names)) for name in reduced]
    jobs += [(analyse_one, (first_seed[key], args.images, args.labels, args.models, settings,
                            feature_names)) for key in analysed]
    results = parallel_map(_call, jobs, int(params["train"]["workers"]))
    networks, studies = results[: len(reduced)], results[len(reduced):]
    study = {"settings": settings, "models": dict(zip(analysed, studies, strict=True)),
             "reduction": {"reference": reference, "networks": networks} if reduced else {}}
    write_json(args.out, json_ready(study))


def _call(function: Any, arguments: tuple[Any, ...]) -> dict[str, Any]:
    return function(*arguments)


if __name__ == "__main__":
    run_stage(main)
