"""Stage label: per split and side, the binary and multi-class label of every sample."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from kinodyn.data.blocks import trial_blocks
from kinodyn.data.features import layout_from_params
from kinodyn.data.splits import SIDES, label_blocks
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_parquet
from kinodyn.pipeline.params import load_params, split_horizon
from kinodyn.pipeline.stage import run_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    label = params["label"]
    block_size = params["encode"]["block_size"]
    layout = layout_from_params(params["dataset"]["features"])
    rows = read_parquet(args.rows)
    frames = []
    for name, members in read_json(args.splits).items():
        horizon = split_horizon(name, label)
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
