"""Stage label: per split and side, the binary and multi-class label of every sample."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from kinodyn.data.features import layout_from_params
from kinodyn.data.splits import label_blocks, side_blocks
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_parquet
from kinodyn.pipeline.params import split_horizon
from kinodyn.pipeline.stage import run_stage


def main(params: dict[str, Any], rows: Path, splits: Path, out: Path) -> None:
    """Write ``out`` (labels.parquet): split, side, horizon and the samples' labels."""
    label = params["label"]
    layout = layout_from_params(params["dataset"]["features"])
    frame = read_parquet(rows)
    frames = []
    for name, members in read_json(splits).items():
        horizon = split_horizon(name, label)
        for side, blocks in side_blocks(frame, members, params["encode"]["block_size"],
                                        layout).items():
            labelled = label_blocks(blocks, horizon, label["feature"], float(label["threshold"]),
                                    layout)
            labelled.insert(0, "horizon", horizon)
            labelled.insert(0, "side", side)
            labelled.insert(0, "split", name)
            frames.append(labelled)
    write_parquet(out, pd.concat(frames, ignore_index=True))


if __name__ == "__main__":
    run_stage(main, "rows", "splits", "out")
