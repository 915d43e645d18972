"""The two scalers of the paper: one for the network, one for people (docs/pipeline.md items 7-8).

Both are fitted on the relative rows of the training trials only and stored as JSON.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class MinMaxScaler:
    """Per-feature min-max to [0, 1], computed as scikit-learn's MinMaxScaler computes it.

    ``data_min`` and ``data_max`` are ``(L,)``; a feature of zero range is left unscaled by range
    (scale 1), as scikit-learn does.
    """

    data_min: np.ndarray
    data_max: np.ndarray
    features: tuple[str, ...]

    @property
    def scale(self) -> np.ndarray:
        data_range = self.data_max - self.data_min
        safe = np.where(data_range < 10 * np.finfo(data_range.dtype).eps, 1.0, data_range)
        return 1.0 / safe

    @property
    def offset(self) -> np.ndarray:
        return -self.data_min * self.scale

    def transform(self, values: np.ndarray) -> np.ndarray:
        """Scale ``(..., L)`` values feature-wise; returns float64 of the same shape."""
        scaled = np.array(values, dtype=np.float64, copy=True)
        scaled *= self.scale
        scaled += self.offset
        return scaled

    def to_json(self) -> dict[str, Any]:
        return {"kind": "minmax", "features": list(self.features),
                "data_min": self.data_min.tolist(), "data_max": self.data_max.tolist()}


@dataclass(frozen=True)
class VisualScaler:
    """Per-group min-max: each feature is scaled by the min and max of its whole group.

    ``group_min`` and ``group_max`` are ``(L,)``: the statistic of the feature's group, so that
    features of a group keep their relative magnitudes (Δp, F and u each share one range).
    """

    group_min: np.ndarray
    group_max: np.ndarray
    groups: tuple[tuple[int, ...], ...]
    features: tuple[str, ...]

    def transform(self, values: np.ndarray) -> np.ndarray:
        """Scale ``(..., L)`` values group-wise; returns float64 of the same shape."""
        data_range = self.group_max - self.group_min
        safe = np.where(data_range == 0, 1.0, data_range)
        return (np.asarray(values, dtype=np.float64) - self.group_min) / safe

    def to_json(self) -> dict[str, Any]:
        return {"kind": "group_minmax", "features": list(self.features),
                "groups": [list(g) for g in self.groups],
                "group_min": self.group_min.tolist(), "group_max": self.group_max.tolist()}


def _check_names(rows: np.ndarray, features: Sequence[str]) -> tuple[str, ...]:
    if rows.ndim != 2 or rows.shape[1] != len(features):
        raise ValueError(f"rows must be (n, {len(features)}) for the features "
                         f"{', '.join(features)}, got shape {rows.shape}")
    return tuple(features)


def fit_minmax(rows: np.ndarray, features: Sequence[str]) -> MinMaxScaler:
    """Fit on ``(n, L)`` rows (all relative rows of the training trials), L named features."""
    names = _check_names(rows, features)
    if rows.shape[0] == 0:
        raise ValueError("cannot fit a scaler on zero rows")
    return MinMaxScaler(data_min=np.min(rows, axis=0), data_max=np.max(rows, axis=0),
                        features=names)


def fit_visual(
    rows: np.ndarray, groups: Sequence[Sequence[int]],
    features: Sequence[str],
) -> VisualScaler:
    """Fit the group scaler on ``(n, L)`` rows; ``groups`` partition the L row indices."""
    names = _check_names(rows, features)
    if rows.shape[0] == 0:
        raise ValueError("cannot fit a scaler on zero rows")
    covered = sorted(i for group in groups for i in group)
    if covered != list(range(len(names))):
        raise ValueError(f"groups {[list(g) for g in groups]} must cover each of the "
                         f"{len(names)} features exactly once")
    group_min = np.empty(rows.shape[1])
    group_max = np.empty(rows.shape[1])
    for group in groups:
        columns = list(group)
        group_min[columns] = rows[:, columns].min()
        group_max[columns] = rows[:, columns].max()
    return VisualScaler(group_min, group_max, tuple(tuple(g) for g in groups), names)


def scalers_from_json(payload: dict[str, Any]) -> tuple[MinMaxScaler, VisualScaler]:
    """Rebuild both scalers from the JSON that the scale stage writes."""
    training, visual = payload["training"], payload["visual"]
    if training.get("kind") != "minmax" or visual.get("kind") != "group_minmax":
        raise ValueError("not a kinodyn scaler file (unexpected 'kind')")
    return (
        MinMaxScaler(np.asarray(training["data_min"], dtype=np.float64),
                     np.asarray(training["data_max"], dtype=np.float64),
                     tuple(str(n) for n in training["features"])),
        VisualScaler(np.asarray(visual["group_min"], dtype=np.float64),
                     np.asarray(visual["group_max"], dtype=np.float64),
                     tuple(tuple(int(i) for i in g) for g in visual["groups"]),
                     tuple(str(n) for n in visual["features"])),
    )
