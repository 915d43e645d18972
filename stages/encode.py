"""Stage encode: per split, the kinodynamic images (network and visual) of every block."""

from __future__ import annotations

from pathlib import Path

from kinodyn.data.encoding import color_table
from kinodyn.data.scaling import scalers_from_json
from kinodyn.data.splits import encode_blocks, side_blocks
from kinodyn.pipeline.artifacts import read_json, read_parquet, write_npz
from kinodyn.pipeline.params import Params
from kinodyn.pipeline.stage import run_stage


def main(params: Params, rows: Path, splits: Path, scalers: Path, out: Path) -> None:
    """Write ``out``/<split>.npz: ``{train,test}_{images,visual,trial,block}``."""
    table = color_table(params.encode.colormap)
    frame = read_parquet(rows)
    fitted = read_json(scalers)
    for name, members in read_json(splits).items():
        training, visual = scalers_from_json(fitted[name])
        arrays = {}
        for side, blocks in side_blocks(frame, members, params.encode.block_size,
                                        params.dataset.layout).items():
            encoded = encode_blocks(blocks, training, visual, table)
            arrays.update({f"{side}_{key}": value for key, value in encoded.items()})
        write_npz(out / f"{name}.npz", arrays)


if __name__ == "__main__":
    run_stage(main, "rows", "splits", "scalers", "out")
