"""Colormaps of the project's own, registered with matplotlib under their names.

How a scaled value meets a colormap (docs/pipeline.md item 9, :mod:`kinodyn.data.encoding`):
the min-max scalers put the training range of each feature on [0, 1], and that value is the
colormap's input as it is, so 0 is the colormap's first colour, 1 its last and 0.5 its middle
(matplotlib's lookup takes table entry ``floor(v * N)`` of ``N`` entries, entry ``i`` being the
map at ``i / (N - 1)``; values outside [0, 1] take the under/over colours).

``seismic_offset`` is matplotlib's ``seismic`` (dark blue, blue, white, red, dark red at 0,
1/4, 1/2, 3/4, 1) re-anchored so that its neutral white sits at 0.75 of the range instead of
the middle: dark blue 0, blue 0.375, white 0.75, red 0.875, dark red 1. Every scaled value
below 0.75 is drawn blue, the middle of the range (0.5) a light blue (1/3, 1/3, 1), the top
quarter red: the issue's "neutral colour not at zero". It has 257 entries, not 256, so that
its table holds white exactly at 0.75 (``N = 4k + 1``: entry ``floor(0.75 N) = 3k`` is the map
at ``3k / 4k``); seismic's own 256 entries put 0.5 on the map at 128/255, a near-white.

Importing this module registers the colormaps (idempotently: a second import, or a second
:func:`register`, changes nothing); :func:`kinodyn.pipeline.rules.colormap` imports it, so the
params' validation, the encode stage and every other user of ``encode.colormap`` see them.
"""

from __future__ import annotations

import matplotlib
from matplotlib.colors import Colormap, LinearSegmentedColormap

#: matplotlib's seismic anchors (RGB), at :data:`SEISMIC_POSITIONS` in seismic itself.
SEISMIC_ANCHORS: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.3), (0.0, 0.0, 1.0), (1.0, 1.0, 1.0), (1.0, 0.0, 0.0), (0.5, 0.0, 0.0))
SEISMIC_POSITIONS: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)

#: Name and neutral (white) position of the re-anchored seismic.
SEISMIC_OFFSET = "seismic_offset"
SEISMIC_OFFSET_NEUTRAL = 0.75
#: Entries of its table: 4k + 1, so that the neutral position is an entry exactly.
SEISMIC_OFFSET_N = 257


def anchored_seismic(name: str, neutral: float, n_colors: int) -> LinearSegmentedColormap:
    """Seismic with its white at ``neutral`` (in (0, 1)): the blue half of seismic stretched
    linearly over [0, neutral], the red half over [neutral, 1]."""
    if not 0 < neutral < 1:
        raise ValueError(f"the neutral position must lie in (0, 1), got {neutral}")
    positions = (0.0, neutral / 2, neutral, (1 + neutral) / 2, 1.0)
    return LinearSegmentedColormap.from_list(
        name, list(zip(positions, SEISMIC_ANCHORS, strict=True)), N=n_colors)


def project_colormaps() -> tuple[Colormap, ...]:
    """Every colormap this module registers."""
    return (anchored_seismic(SEISMIC_OFFSET, SEISMIC_OFFSET_NEUTRAL, SEISMIC_OFFSET_N),)


def register() -> None:
    """Register :func:`project_colormaps` with ``matplotlib.colormaps`` where their name is
    free (a name taken already, by an earlier call, is left as it is)."""
    for cmap in project_colormaps():
        if cmap.name not in matplotlib.colormaps:
            matplotlib.colormaps.register(cmap)


register()
