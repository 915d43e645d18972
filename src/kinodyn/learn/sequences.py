"""The ConvLSTM's inputs: image sequences of consecutive blocks of one trial (docs/pipeline.md
item 11)."""

from __future__ import annotations

import numpy as np


def sequence_inputs(
    frames: np.ndarray, image_index: np.ndarray, block: np.ndarray, length: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Image sequences ending at each sample's own image, never crossing two trials.

    ``frames`` ``(B, 3, L, M)`` holds every relative block of a set of trials, contiguous per
    trial in block order; sample ``i`` is frame ``image_index[i]`` with relative block number
    ``block[i]`` (0 for a trial's first block). Returns ``(sequences, keep)``: ``keep`` ``(N,)``
    bool is ``block >= length - 1`` and ``sequences`` ``(N', length, 3, L, M)`` float32 holds,
    for each kept sample, frames ``image_index - length + 1 .. image_index``, oldest first.
    """
    if length < 1:
        raise ValueError(f"sequence length must be >= 1, got {length}")
    image_index = np.asarray(image_index, dtype=np.int64)
    block = np.asarray(block, dtype=np.int64)
    if image_index.shape != block.shape or image_index.ndim != 1:
        raise ValueError(
            f"image_index and block must be equal-length 1-D arrays, got shapes "
            f"{image_index.shape} and {block.shape}"
        )
    keep = block >= length - 1
    last = image_index[keep]
    offsets = np.arange(-(length - 1), 1, dtype=np.int64)
    rows = last[:, None] + offsets[None, :]
    if rows.size and (rows.min() < 0 or rows.max() >= len(frames)):
        raise ValueError(
            f"image_index refers to frames outside 0 .. {len(frames) - 1}: frames must hold every "
            f"relative block of the samples' trials"
        )
    return np.asarray(frames[rows], dtype=np.float32), keep
