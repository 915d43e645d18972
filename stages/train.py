"""Stage train: every model of params' `models`, once per seed, in parallel processes."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from kinodyn.learn.experiment import RunSpec, run_specs, train_run
from kinodyn.pipeline.artifacts import read_parquet, write_tsv
from kinodyn.pipeline.parallel import parallel_map
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def train_one(spec: RunSpec, images: Path, labels: Path, models: Path) -> list[dict[str, Any]]:
    return train_run(spec, images, read_parquet(labels), spec.run.checkpoint(models))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--images", required=True, type=Path)
    parser.add_argument("--labels", required=True, type=Path)
    parser.add_argument("--models", required=True, type=Path, help="folder of checkpoints")
    parser.add_argument("--curves", required=True, type=Path, help="folder of per-epoch TSV")
    args = parser.parse_args()
    params = load_params()
    # the slow ConvLSTM runs first, so the CNN runs fill the other worker meanwhile
    specs = sorted(run_specs(params), key=lambda spec: spec.architecture != "eventnet_clstm")
    curves = parallel_map(train_one, [(s, args.images, args.labels, args.models) for s in specs],
                          int(params["train"]["workers"]))
    for spec, curve in zip(specs, curves, strict=True):
        write_tsv(spec.run.curve(args.curves), curve)


if __name__ == "__main__":
    run_stage(main)
