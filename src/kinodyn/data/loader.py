"""The one-call loader for notebooks: ``kinodyn.load_split`` (raw trials -> images, labels).

It runs the stages' own functions (:mod:`kinodyn.data.splits`) in memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from kinodyn.data.encoding import color_table
from kinodyn.data.ingest import ingest
from kinodyn.data.scaling import MinMaxScaler, VisualScaler
from kinodyn.data.splits import encode_blocks, fit_split_scalers, label_blocks, side_blocks
from kinodyn.errors import ConfigError
from kinodyn.pipeline.params import Params, load_params, read_params


@dataclass(frozen=True)
class Samples:
    """Labelled samples of one side of a split.

    ``images`` ``(N, 3, L, M)`` float32 network input, ``visual`` the same drawn with the visual
    scaler; ``labels``/``multiclass`` ``(N,)`` int64; ``trial`` ``(N,)`` str; ``block`` ``(N,)``.
    ``frames`` ``(B, 3, L, M)`` holds every relative block of the side's trials and
    ``image_index`` maps each sample to its row there (to build image sequences).
    """

    images: np.ndarray
    visual: np.ndarray
    labels: np.ndarray
    multiclass: np.ndarray
    trial: np.ndarray
    block: np.ndarray
    frames: np.ndarray
    image_index: np.ndarray

    def __len__(self) -> int:
        return int(self.labels.shape[0])


def make_samples(encoded: dict[str, np.ndarray], labelled: pd.DataFrame) -> Samples:
    index = labelled["image_index"].to_numpy(np.int64)
    return Samples(
        images=encoded["images"][index], visual=encoded["visual"][index],
        labels=labelled["label"].to_numpy(np.int64),
        multiclass=labelled["multiclass"].to_numpy(np.int64),
        trial=labelled["trial"].to_numpy(str), block=labelled["block"].to_numpy(np.int64),
        frames=encoded["images"], image_index=index)


@dataclass(frozen=True)
class SplitData:
    name: str
    train: Samples
    test: Samples
    training_scaler: MinMaxScaler
    visual_scaler: VisualScaler


def load_split(
    params: Params | str | Path = "params.yaml",
    split: str = "random",
    raw_dir: str | Path | None = None,
    descriptions: str | Path | None = None,
    horizon: int | None = None,
) -> SplitData:
    """Read the raw trials and return one split's images and labels, as the pipeline makes them.

    Every setting comes from ``params`` (:class:`~kinodyn.pipeline.params.Params`, or the path
    of a params.yaml, read and checked): the dataset's features, objects and folds, the block
    size and colormap, the label rule. ``split`` is ``random``, the generalization split or
    ``loo_<object>``. ``raw_dir`` and ``descriptions`` default to the dataset's own
    (``dataset.raw_dir``, ``dataset.descriptions``), ``horizon`` to the split's H
    (``label.horizon`` for random, ``label.heldout_horizon`` otherwise).
    """
    if not isinstance(params, Params):
        params = read_params(load_params(params, validate=False))
    dataset, block_size = params.dataset, params.encode.block_size
    horizon = params.label.horizon_of(split) if horizon is None else horizon
    layout = dataset.layout
    data = ingest(Path(raw_dir or dataset.raw_dir), Path(descriptions or dataset.descriptions),
                  dataset.objects, dataset.unknown_object_fold, block_size, horizon,
                  layout=layout)
    if split not in data.splits:
        raise ConfigError(f"unknown split {split!r}: one of {', '.join(data.splits)}")
    members = data.splits[split]
    training_scaler, visual_scaler = fit_split_scalers(data.rows, members["train"], block_size,
                                                       layout)
    table = color_table(params.encode.colormap)
    sides = {}
    for side, blocks in side_blocks(data.rows, members, block_size, layout).items():
        encoded = encode_blocks(blocks, training_scaler, visual_scaler, table)
        sides[side] = make_samples(encoded, label_blocks(blocks, horizon, params.label.feature,
                                                         params.label.threshold, layout))
    return SplitData(split, sides["train"], sides["test"], training_scaler, visual_scaler)
