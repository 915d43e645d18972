"""Stage trust: sanity checks, second opinions, deletion test and model reduction."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.artifacts import read_npz, read_parquet, write_json
from kinodyn.config import load_params, run_stage
from kinodyn.experiment import run_specs
from kinodyn.trust_study import analyse_model, json_ready, reduction_study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--images", required=True, type=Path)
    parser.add_argument("--labels", required=True, type=Path)
    parser.add_argument("--models", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    settings = params["trust"]
    labels = read_parquet(args.labels)
    first_seed = {}
    for spec in run_specs(params):
        first_seed.setdefault(spec.model, spec)
    study = {"settings": settings, "models": {}, "reduction": {}}
    for key in settings["models"]:
        spec = first_seed[key]
        encoded = read_npz(args.images / f"{spec.split}.npz")
        study["models"][key] = analyse_model(spec, args.models / f"{spec.run_id}.safetensors",
                                             encoded, labels, settings)
        if key == settings["reduction_reference"]:
            study["reduction"] = {"reference": key, "networks": reduction_study(
                spec, encoded, labels, list(settings["reduced"]))}
    write_json(args.out, json_ready(study))


if __name__ == "__main__":
    run_stage(main)
