"""Stage gradcam: predictions and raw Grad-CAM maps of every run, train and test samples."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.explain.maps import explain_run
from kinodyn.learn.experiment import RunSpec, run_specs
from kinodyn.pipeline.artifacts import read_parquet
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def explain_one(spec: RunSpec, images: Path, labels: Path, models: Path, out: Path,
                variant: str, batch_size: int) -> None:
    explain_run(spec, images, read_parquet(labels), spec.run.checkpoint(models),
                spec.run.explanation(out), variant=variant, batch_size=batch_size)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--images", required=True, type=Path)
    parser.add_argument("--labels", required=True, type=Path)
    parser.add_argument("--models", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path, help="folder of <run>.npz")
    args = parser.parse_args()
    params = load_params()
    settings = params["gradcam"]
    specs = sorted(run_specs(params), key=lambda spec: spec.architecture != "eventnet_clstm")
    parallel_map(explain_one, [(s, args.images, args.labels, args.models, args.out,
                                settings["variant"], int(settings["batch_size"]))
                               for s in specs], int(params["train"]["workers"]))


if __name__ == "__main__":
    run_stage(main)
