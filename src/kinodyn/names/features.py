"""The features of a dataset: which file and column each comes from, its image row, its group.

A dataset is any number ``L`` of synchronous features. Each is read from one column of one
topic file of a trial folder (``rostopic echo -p`` CSV, rows aligned by ``field.header.seq``)
and becomes one image row, in the order listed. A *relative* feature (a position) is made
relative to the last row of the previous block; the others are taken as they are. The visual
scaler gives every feature of a *group* one common range, so that Δp, F and u each keep their
relative magnitudes. The paper's nine features are :data:`PAPER_FEATURES`; a dataset config
lists its own under ``dataset.features`` (docs/own-data.md).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from kinodyn.errors import ConfigError

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_FIELDS = ("name", "file", "column", "group", "relative", "symbol")
#: Keys a feature may have: ``bounds``, ``[low, high]``, the values ingest accepts (see
#: :func:`kinodyn.data.plausibility.check_plausible`; absent: a bound from the data's own spread).
_OPTIONAL = ("bounds",)


@dataclass(frozen=True)
class Feature:
    """One image row.

    ``name``: the rows table's column (``p_x``); ``file`` and ``column``: where it is read
    (``positions.txt``, ``field.vector.x``); ``group``: its visual-scaler group;
    ``relative``: made relative to the previous block's last row; ``symbol``: how figures and
    reports write it (``Δp_x``); ``bounds``: the plausible raw values ``(low, high)``, or
    None for a bound from the data's spread.
    """

    name: str
    file: str
    column: str
    group: str
    relative: bool
    symbol: str
    bounds: tuple[float, float] | None = None

    @property
    def block_name(self) -> str:
        """Its name in a relative block: ``d`` + name for a relative feature (``dp_x``)."""
        return f"d{self.name}" if self.relative else self.name


@dataclass(frozen=True)
class FeatureLayout:
    """The ordered features of a dataset; image row ``i`` is ``features[i]``."""

    features: tuple[Feature, ...]

    def __post_init__(self) -> None:
        if not self.features:
            raise ConfigError("dataset.features lists no feature")
        for names in (self.names, self.block_names, self.symbols):
            duplicated = sorted({n for n in names if names.count(n) > 1})
            if duplicated:
                raise ConfigError(f"dataset.features: {duplicated[0]!r} appears more than once")
        first_reader: dict[tuple[str, str], str] = {}
        for feature in self.features:
            source = (feature.file, feature.column)
            if source in first_reader:
                raise ConfigError(f"dataset.features: {feature.name!r} reads {source[1]} of "
                                  f"{source[0]}, as {first_reader[source]!r} does")
            first_reader[source] = feature.name

    def __len__(self) -> int:
        return len(self.features)

    @property
    def names(self) -> tuple[str, ...]:
        """Rows-table column of each feature, in row order (``p_x`` ...)."""
        return tuple(f.name for f in self.features)

    @property
    def block_names(self) -> tuple[str, ...]:
        """Name of each image row (``dp_x`` ... ``F_x`` ...)."""
        return tuple(f.block_name for f in self.features)

    @property
    def symbols(self) -> tuple[str, ...]:
        return tuple(f.symbol for f in self.features)

    @property
    def symbol_of(self) -> dict[str, str]:
        """Block name -> symbol."""
        return dict(zip(self.block_names, self.symbols, strict=True))

    @property
    def relative_rows(self) -> tuple[int, ...]:
        """Row indices of the relative features."""
        return tuple(i for i, f in enumerate(self.features) if f.relative)

    @property
    def groups(self) -> tuple[tuple[int, ...], ...]:
        """Row indices of each group, groups in order of first appearance."""
        order: dict[str, list[int]] = {}
        for row, feature in enumerate(self.features):
            order.setdefault(feature.group, []).append(row)
        return tuple(tuple(rows) for rows in order.values())

    @property
    def sources(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """``(file, its value columns)`` in order of first appearance; columns in row order."""
        order: dict[str, list[str]] = {}
        for feature in self.features:
            order.setdefault(feature.file, []).append(feature.column)
        return tuple((file, tuple(columns)) for file, columns in order.items())

    @property
    def source_rows(self) -> tuple[int, ...]:
        """For each feature, its column in the concatenation of :attr:`sources`' columns."""
        flat = [(file, column) for file, columns in self.sources for column in columns]
        return tuple(flat.index((f.file, f.column)) for f in self.features)

    def row(self, name: str) -> int:
        """Image row of a feature, by its name (``p_z``) or block name (``dp_z``)."""
        for index, feature in enumerate(self.features):
            if name in (feature.name, feature.block_name):
                return index
        raise ConfigError(f"no feature {name!r}: the dataset's features are "
                          f"{', '.join(self.names)}")

    def to_params(self) -> list[dict[str, Any]]:
        return [{key: getattr(f, key) for key in _FIELDS}
                | ({"bounds": list(f.bounds)} if f.bounds is not None else {})
                for f in self.features]


def layout_from_params(entries: Sequence[Mapping[str, Any]]) -> FeatureLayout:
    """The layout of ``dataset.features``: a list of mappings with the keys of :class:`Feature`.

    Every problem is a :class:`~kinodyn.errors.ConfigError` naming the entry and the key.
    """
    if not isinstance(entries, Sequence) or isinstance(entries, str):
        raise ConfigError("dataset.features must be a list of features")
    features = []
    for index, entry in enumerate(entries):
        where = f"dataset.features[{index}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{where} must be a mapping with keys {', '.join(_FIELDS)}")
        missing = [key for key in _FIELDS if key not in entry]
        unknown = sorted(set(entry) - set(_FIELDS) - set(_OPTIONAL))
        if missing or unknown:
            raise ConfigError(f"{where}: missing keys {missing}, unknown keys {unknown} "
                              f"(a feature has {', '.join(_FIELDS)}, and may have "
                              f"{', '.join(_OPTIONAL)})")
        for key in ("name", "file", "column", "group", "symbol"):
            if not isinstance(entry[key], str) or not entry[key]:
                raise ConfigError(f"{where}.{key} must be a non-empty string, got "
                                  f"{entry[key]!r}")
        if not _NAME.fullmatch(entry["name"]):
            raise ConfigError(f"{where}.name {entry['name']!r} must be a letter followed by "
                              f"letters, digits or _")
        if not isinstance(entry["relative"], bool):
            raise ConfigError(f"{where}.relative must be true or false, got "
                              f"{entry['relative']!r}")
        features.append(Feature(**{key: entry[key] for key in _FIELDS},
                                bounds=_bounds(where, entry.get("bounds"))))
    return FeatureLayout(tuple(features))


def _bounds(where: str, value: Any) -> tuple[float, float] | None:
    """``[low, high]`` of a feature entry as floats; None where the entry has none."""
    if value is None:
        return None
    if (not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value) or not value[0] < value[1]):
        raise ConfigError(f"{where}.bounds must be [low, high], two finite numbers with "
                          f"low < high, got {value!r}")
    return float(value[0]), float(value[1])


def _paper_feature(name: str, file: str, column: str, group: str, symbol: str) -> Feature:
    return Feature(name, file, column, group, group == "displacement", symbol)


#: The paper's nine features (docs/pipeline.md item 1): end-effector position (made relative),
#: sensed force, control input; rows p_x, p_y, p_z, F_x, F_y, F_z, u_x, u_y, u_z.
PAPER_FEATURES = FeatureLayout(tuple(
    _paper_feature(f"{kind}_{axis}", file, f"{prefix}.{axis}", group, f"{symbol}_{axis}")
    for kind, file, prefix, group, symbol in (
        ("p", "positions.txt", "field.vector", "displacement", "Δp"),
        ("F", "forces.txt", "field.wrench.force", "force", "F"),
        ("u", "f_ref.txt", "field.vector", "input", "u"),
    )
    for axis in ("x", "y", "z")
))
