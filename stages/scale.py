"""Stage scale: per split, the training and visual scalers fitted on its training trials."""

from __future__ import annotations

from pathlib import Path

from kinodyn.data.splits import fit_split_scalers
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_json
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, rows: Path, splits: Path, out: Path) -> None:
    """Write ``out`` (scalers.json): per split, both scalers fitted on its training trials."""
    table = read_parquet(rows)
    scalers = {}
    for name, members in read_json(splits).items():
        training, visual = fit_split_scalers(table, members["train"], params.encode.block_size,
                                             params.dataset.layout)
        scalers[name] = {"training": training.to_json(), "visual": visual.to_json()}
    write_json(out, scalers)


if __name__ == "__main__":
    run_stage(main, "rows", "splits", "out")
