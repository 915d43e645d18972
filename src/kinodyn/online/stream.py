"""Rows of a live stream, checked as ingest checks file lines, assembled into relative blocks.

A *row* is one synchronous timestep, as a ROS callback receives it: a mapping with ``seq``
(``field.header.seq``), ``stamp_ns`` (``field.header.stamp``) and one value per feature name
of the layout (``p_x`` ... ``u_z``), numbers or text. A row is refused with the
:class:`~kinodyn.errors.RawDataError` ingest would raise on the same file line
(:func:`kinodyn.data.rawformat.cell_reason`, :func:`~kinodyn.data.rawformat.backwards_reason`):
``line`` is the line the row would have in its topic file (the n-th row pushed, refused ones
included, is line n + 1 under the header). A refused row changes nothing: the stream goes on
with the next one, and its blocks are made of the accepted rows.

With the run's :class:`~kinodyn.data.plausibility.Limits`, a row is also refused where a value
the network would see is implausible (:func:`kinodyn.data.plausibility.first_implausible`: a
relative feature's step from the last accepted row, the others as they are), the error naming
the message's seq and stamp. A row that repeats the last accepted one's seq and stamp is the
same message delivered twice: it is dropped with a warning (kept, it would shift every later
block by one row). A row that is not a mapping is refused in one line.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.plausibility import (
    Limits,
    first_implausible,
    implausible_error,
    network_values,
)
from kinodyn.data.rawformat import SEQ_COLUMN, STAMP_COLUMN, backwards_reason, parse_cell
from kinodyn.errors import RawDataError
from kinodyn.names.features import FeatureLayout

logger = logging.getLogger(__name__)

Row = Mapping[str, object]


@dataclass(frozen=True)
class CompletedBlock:
    """A block of M accepted rows made relative: ``values`` ``(M, L)`` float64, ``block`` its
    relative number (0 = the stream's raw block 1), ``first_row`` the 0-based index of its
    first accepted row, ``stamp_ns`` its last row's stamp."""

    values: np.ndarray
    block: int
    first_row: int
    stamp_ns: int


class RowStream:
    """Accepts rows one at a time; returns a :class:`CompletedBlock` when one is complete."""

    def __init__(self, layout: FeatureLayout, block_size: int, trial: str = "stream",
                 limits: Limits | None = None) -> None:
        self.layout = layout
        self.block_size = block_size
        self.trial = trial
        self.limits = limits  # None: no plausibility check (the values as they come)
        self.reset()

    def reset(self, trial: str | None = None) -> None:
        """Forget every row: the next row starts a new trial (named ``trial`` in errors)."""
        if trial is not None:
            self.trial = trial
        self.pushed = 0
        self.accepted = 0
        self._last: tuple[int, int] | None = None  # (seq, stamp_ns) of the last accepted row
        self._last_values: np.ndarray | None = None  # its values (L,)
        self._rows: list[np.ndarray] = []
        self._previous: np.ndarray | None = None  # the last complete raw block (M, L)

    @property
    def _line(self) -> int:
        """The file line of the row being checked: the n-th row pushed is line n + 1."""
        return self.pushed + 2

    def _cell(self, row: Row, key: str, file: str, column: str, integer: bool) -> int | float:
        if key not in row:
            raise RawDataError(self.trial, file, f"column is missing from the row (it has "
                               f"{', '.join(map(str, row))})", line=self._line,
                               column=column)
        value = row[key]
        try:
            return parse_cell(value if isinstance(value, str) else str(value), integer)
        except ValueError as error:
            raise RawDataError(self.trial, file, str(error), line=self._line,
                               column=column) from None

    def check(self, row: Row) -> tuple[int, int, np.ndarray]:
        """``(seq, stamp_ns, values (L,))`` of a row, or the error ingest gives its line."""
        reference = self.layout.sources[0][0]
        if not isinstance(row, Mapping):
            raise RawDataError(self.trial, reference, f"the row is {type(row).__name__}, not a "
                               "mapping of seq, stamp_ns and the feature names",
                               line=self._line)
        seq = int(self._cell(row, "seq", reference, SEQ_COLUMN, True))
        stamp = int(self._cell(row, "stamp_ns", reference, STAMP_COLUMN, True))
        values = np.array([self._cell(row, f.name, f.file, f.column, False)
                           for f in self.layout.features], dtype=np.float64)
        if self._last is not None and stamp < self._last[1]:
            raise RawDataError(self.trial, reference, backwards_reason(stamp, self._last[1]),
                               line=self._line, column=STAMP_COLUMN)
        if self.limits is not None and (seq, stamp) != self._last:
            self._check_plausible(self.limits, seq, stamp, values)
        return seq, stamp, values

    def _check_plausible(self, limits: Limits, seq: int, stamp: int, values: np.ndarray) -> None:
        """The error of the row's first implausible value (the rule of ingest), if any: of what
        the network sees (:func:`~kinodyn.data.plausibility.network_values`, a relative
        feature as its step from the last accepted row)."""
        rows = values[None] if self._last_values is None else np.stack([self._last_values,
                                                                         values])
        seen = network_values(rows, self.layout)[-1]
        found = first_implausible(seen[None], limits)
        if found is not None:
            raise implausible_error(self.trial, self.layout, limits, found[1], seen[found[1]],
                                    self._line, f"message seq {seq}, stamp {stamp}: ")

    def push(self, row: Row) -> CompletedBlock | None:
        """Accept one row; the relative block it completes, if any (raw block 0 gives none)."""
        try:
            seq, stamp, values = self.check(row)
        finally:
            self.pushed += 1
        if (seq, stamp) == self._last:
            logger.warning("trial %s: line %d repeats the last accepted message (seq %d, stamp "
                           "%d): delivered twice, dropped", self.trial, self.pushed + 1, seq,
                           stamp)
            return None
        if self._last is not None and seq != self._last[0] + 1:
            logger.warning("trial %s: field.header.seq is not consecutive at line %d: %d -> %d; "
                           "the rows are kept as they are, so blocks span the gap",
                           self.trial, self.pushed + 1, self._last[0], seq)
        self._last, self._last_values = (seq, stamp), values
        self._rows.append(values)
        self.accepted += 1
        if len(self._rows) < self.block_size:
            return None
        block, self._rows = np.stack(self._rows), []
        previous, self._previous = self._previous, block
        if previous is None:
            return None
        relative = relative_blocks(np.concatenate([previous, block]), self.block_size,
                                   self.layout.relative_rows)[0]
        number = self.accepted // self.block_size - 2
        return CompletedBlock(relative, number, self.accepted - self.block_size, stamp)
