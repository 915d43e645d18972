"""Kinodynamic images: scaled blocks drawn through a matplotlib colormap (docs/pipeline.md item 9).

The colour lookup is done for all blocks at once with the colormap's own table and the same
index arithmetic as :meth:`matplotlib.colors.Colormap.__call__`, so every pixel equals what
``cmap(value)[:3]`` returns, out-of-range (under/over colours) and NaN (bad colour) included.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinodyn.pipeline.rules import colormap


@dataclass(frozen=True)
class ColorTable:
    """``rgb`` is ``(N + 3, 3)`` float64: the N colours, then under, over and bad."""

    name: str
    n_colors: int
    rgb: np.ndarray


def color_table(name: str) -> ColorTable:
    """The lookup table of a registered matplotlib colormap."""
    cmap = colormap(name)
    n = cmap.N
    table = np.vstack([cmap(np.arange(n)), cmap.get_under(), cmap.get_over(), cmap.get_bad()])
    return ColorTable(name=name, n_colors=n, rgb=np.ascontiguousarray(table[:, :3]))


def color_indices(values: np.ndarray, n_colors: int) -> np.ndarray:
    """Row of the colour table for each float64 value (matplotlib's arithmetic)."""
    scaled = np.asarray(values, dtype=np.float64) * n_colors
    scaled[scaled == n_colors] = n_colors - 1
    under = scaled < 0
    over = scaled >= n_colors
    bad = np.isnan(scaled)
    with np.errstate(invalid="ignore"):
        index = scaled.astype(np.intp)
    index[under] = n_colors
    index[over] = n_colors + 1
    index[bad] = n_colors + 2
    return index


def encode_images(scaled_blocks: np.ndarray, table: ColorTable) -> np.ndarray:
    """Draw scaled blocks as images.

    ``scaled_blocks`` is ``(N, M, L)`` (timesteps x features). Returns ``(N, 3, L, M)`` float32,
    channels first: row i is feature i, column j timestep j.
    """
    index = color_indices(scaled_blocks.transpose(0, 2, 1), table.n_colors)  # (N, L, M)
    rgb = table.rgb.astype(np.float32).take(index, axis=0)  # (N, L, M, 3)
    return np.ascontiguousarray(rgb.transpose(0, 3, 1, 2))
