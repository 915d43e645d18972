"""Stage ingest: raw trial files -> rows table, trials table, splits (data/interim)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kinodyn.data.features import layout_from_params
from kinodyn.data.ingest import ingest
from kinodyn.pipeline.artifacts import write_json, write_parquet
from kinodyn.pipeline.stage import run_stage


def main(params: dict[str, Any], rows: Path, trials: Path, splits: Path) -> None:
    """Read ``dataset.raw_dir`` and write the rows, trials and splits tables."""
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
    write_parquet(rows, result.rows)
    write_parquet(trials, result.trials)
    write_json(splits, result.splits)


if __name__ == "__main__":
    run_stage(main, "rows", "trials", "splits")
