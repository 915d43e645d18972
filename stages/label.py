"""Stage label: per split and side, the binary and multi-class label of every sample."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from kinodyn.artifacts import read_json, read_parquet, write_parquet
from kinodyn.blocks import trial_blocks
from kinodyn.config import (
    check_block_size,
    check_label_params,
    load_params,
    run_stage,
    split_horizon,
)
from kinodyn.dataset import SIDES, label_blocks
from kinodyn.features import layout_from_params
from kinodyn.ingest import check_trial_length


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    label = params["label"]
    check_label_params(label)
    block_size = check_block_size(params["encode"]["block_size"])
    layout = layout_from_params(params["dataset"]["features"])
    rows = read_parquet(args.rows)
    n_rows = rows.groupby("trial", sort=False).size()
    frames = []
    for name, members in read_json(args.splits).items():
        horizon = split_horizon(name, label)
        for trial in sorted({t for side in SIDES for t in members[side]}):
            check_trial_length(trial, int(n_rows[trial]), block_size, horizon, layout)
        for side in SIDES:
            blocks = trial_blocks(rows, members[side], block_size, layout)
            labelled = label_blocks(blocks, horizon, label["feature"], float(label["threshold"]),
                                    layout)
            labelled.insert(0, "horizon", horizon)
            labelled.insert(0, "side", side)
            labelled.insert(0, "split", name)
            frames.append(labelled)
    write_parquet(args.out, pd.concat(frames, ignore_index=True))


if __name__ == "__main__":
    run_stage(main)
