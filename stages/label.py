"""Stage label: per split and side, the binary and multi-class label of every sample."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from kinodyn.data.labels import check_trial_length
from kinodyn.data.splits import label_blocks, side_blocks
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_parquet
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, rows: Path, splits: Path, out: Path) -> None:
    """Write ``out`` (labels.parquet): split, side, horizon and the samples' labels; stop on a
    trial too short for one sample at its split's H (the check lives here, where H is used)."""
    label, layout = params.label, params.dataset.layout
    frame = read_parquet(rows)
    n_rows = frame.groupby("trial", sort=False).size()
    frames = []
    for name, members in read_json(splits).items():
        horizon = label.horizon_of(name)
        for trial in sorted({t for side in members.values() for t in side}):
            check_trial_length(trial, int(n_rows[trial]), params.encode.block_size, horizon,
                               layout)
        for side, blocks in side_blocks(frame, members, params.encode.block_size,
                                        layout).items():
            labelled = label_blocks(blocks, horizon, label.feature, label.threshold, layout)
            labelled.insert(0, "horizon", horizon)
            labelled.insert(0, "side", side)
            labelled.insert(0, "split", name)
            frames.append(labelled)
    write_parquet(out, pd.concat(frames, ignore_index=True))


if __name__ == "__main__":
    run_stage(main, "rows", "splits", "out")
