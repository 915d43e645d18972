"""Stage encode: per split, the kinodynamic images (network and visual) of every block."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.data.blocks import trial_blocks
from kinodyn.data.encoding import color_table
from kinodyn.data.features import layout_from_params
from kinodyn.data.scaling import scalers_from_json
from kinodyn.data.splits import SIDES, encode_blocks
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_npz
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    parser.add_argument("--scalers", required=True, type=Path)
    parser.add_argument("--out", required=True, type=Path, help="folder of <split>.npz")
    args = parser.parse_args()
    params = load_params()
    block_size = params["encode"]["block_size"]
    table = color_table(params["encode"]["colormap"])
    layout = layout_from_params(params["dataset"]["features"])
    rows = read_parquet(args.rows)
    scalers = read_json(args.scalers)
    for name, members in read_json(args.splits).items():
        training, visual = scalers_from_json(scalers[name])
        arrays = {}
        for side in SIDES:
            encoded = encode_blocks(trial_blocks(rows, members[side], block_size, layout),
                                    training, visual, table)
            arrays.update({f"{side}_{key}": value for key, value in encoded.items()})
        write_npz(args.out / f"{name}.npz", arrays)


if __name__ == "__main__":
    run_stage(main)
