"""Stage ingest: raw trial files -> rows table, trials table, splits (data/interim)."""

from __future__ import annotations

import argparse
from pathlib import Path

from kinodyn.data.features import layout_from_params
from kinodyn.data.ingest import ingest
from kinodyn.pipeline.artifacts import write_json, write_parquet
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rows", required=True, type=Path)
    parser.add_argument("--trials", required=True, type=Path)
    parser.add_argument("--splits", required=True, type=Path)
    args = parser.parse_args()
    params = load_params()
    dataset, label = params["dataset"], params["label"]
    result = ingest(
        raw_dir=Path(dataset["raw_dir"]),
        descriptions_path=Path(dataset["descriptions"]),
        objects=dataset["objects"],
        unknown_object_fold=dataset["unknown_object_fold"],
        block_size=params["encode"]["block_size"],
        max_horizon=max(label["horizon"], label["heldout_horizon"]),
        generalization_split=dataset["generalization_split"],
        layout=layout_from_params(dataset["features"]),
    )
    write_parquet(args.rows, result.rows)
    write_parquet(args.trials, result.trials)
    write_json(args.splits, result.splits)


if __name__ == "__main__":
    run_stage(main)
