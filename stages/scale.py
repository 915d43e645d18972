"""Stage scale: per split, the training and visual scalers fitted on its training trials."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.artifacts import read_json, read_parquet, write_json
from kinodyn.config import check_block_size, load_params, run_stage
from kinodyn.dataset import fit_split_scalers
from kinodyn.features import layout_from_params


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    block_size = check_block_size(params["encode"]["block_size"])
    layout = layout_from_params(params["dataset"]["features"])
    rows = read_parquet(args.rows)
    scalers = {}
    for name, members in read_json(args.splits).items():
        training, visual = fit_split_scalers(rows, members["train"], block_size, layout)
        scalers[name] = {"training": training.to_json(), "visual": visual.to_json()}
    write_json(args.out, scalers)


if __name__ == "__main__":
    run_stage(main)
