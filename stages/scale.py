"""Stage scale: per split, the training and visual scalers fitted on its training trials."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.data.features import layout_from_params
from kinodyn.data.splits import fit_split_scalers
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_json
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    block_size = params["encode"]["block_size"]
    layout = layout_from_params(params["dataset"]["features"])
    rows = read_parquet(args.rows)
    scalers = {}
    for name, members in read_json(args.splits).items():
        training, visual = fit_split_scalers(rows, members["train"], block_size, layout)
        scalers[name] = {"training": training.to_json(), "visual": visual.to_json()}
    write_json(args.out, scalers)


if __name__ == "__main__":
    run_stage(main)
