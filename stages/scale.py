"""Stage scale: per split, the training and visual scalers fitted on its training trials."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinodyn.data.features import layout_from_params
from kinodyn.data.splits import fit_split_scalers
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_json
from kinodyn.pipeline.stage import run_stage


def main(params: dict[str, Any], rows: Path, splits: Path, out: Path) -> None:
    """Write ``out`` (scalers.json): per split, both scalers fitted on its training trials."""
    layout = layout_from_params(params["dataset"]["features"])
    table = read_parquet(rows)
    scalers = {}
    for name, members in read_json(splits).items():
        training, visual = fit_split_scalers(table, members["train"],
                                             params["encode"]["block_size"], layout)
        scalers[name] = {"training": training.to_json(), "visual": visual.to_json()}
    write_json(out, scalers)


if __name__ == "__main__":
    run_stage(main, "rows", "splits", "out")
