"""Stage ingest: raw trial files (CSV folders or ROS bags) -> rows table, trials table, splits
(data/interim)."""

from __future__ import annotations

from pathlib import Path

from kinodyn.data.bagsource import BagSource
from kinodyn.data.ingest import ingest
from kinodyn.pipeline.artifacts import write_json, write_parquet
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, rows: Path, trials: Path, splits: Path) -> None:
    """Read ``dataset.raw_dir`` and write the rows, trials and splits tables."""
    dataset = params.dataset
    bag = dataset.bag
    result = ingest(
        raw_dir=Path(dataset.raw_dir),
        descriptions_path=Path(dataset.descriptions),
        objects=list(dataset.objects),
        unknown_object_fold=dataset.unknown_object_fold,
        generalization_split=dataset.generalization_split,
        layout=dataset.layout,
        source=None if bag is None else BagSource(
            dataset.layout, bag.topics, bag.max_age_s, bag.typestore, bag.trials,
            Path(dataset.descriptions)),
    )
    write_parquet(rows, result.rows)
    write_parquet(trials, result.trials)
    write_json(splits, result.splits)


if __name__ == "__main__":
    run_stage(main, "rows", "trials", "splits")
