"""Ingest's bag source: which bags hold which trials, one bag per trial or time windows.

``dataset.bag.trials: one_per_bag``: each bag ``<raw_dir>/<split folder>/<day>/<trial>``
(``.bag``, ``.mcap``, ``.db3`` or a ROS 2 bag folder) is the trial ``<day>/<trial>``.
``windows``: the descriptions file (still the CSV of :mod:`kinodyn.data.descriptions`) names
each trial's bag and time window in three more columns, ``Bag`` (its path under a split folder,
``06_05/session.bag``), ``Start (s)`` and ``End (s)`` (seconds after the first header stamp
of the bag's reference topic; the trial has the reference rows stamped in ``[start, end)``);
a trial is in each split folder that holds its bag. A bag is read once for all its windows.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from kinodyn.data.bags import (
    BagTopic,
    bag_digest,
    is_bag,
    read_bag_trial,
    read_topics,
    topic_layout,
)
from kinodyn.data.ingest import Trial
from kinodyn.data.plausibility import check_plausible
from kinodyn.data.rawformat import DESCRIPTION_SEPARATOR, SPLIT_FOLDERS
from kinodyn.errors import BagDataError, RawDataError
from kinodyn.names.features import FeatureLayout

#: The descriptions file's columns of a trial's bag and window (``trials: windows``).
WINDOW_COLUMNS: tuple[str, ...] = ("Folder name", "Bag", "Start (s)", "End (s)")


def read_windows(path: Path) -> dict[str, tuple[str, float, float]]:
    """``{trial: (bag path under a split folder, start s, end s)}`` of the descriptions file
    (``;``-separated, decimal commas allowed); a RawDataError naming its line and column."""
    name = path.name
    if not path.is_file():
        raise RawDataError(None, name, f"descriptions file is missing at {path}")
    numbered = [(n, line) for n, line in enumerate(path.read_text(encoding="utf-8-sig")
                                                   .splitlines(), start=1) if line.strip()]
    if not numbered:
        raise RawDataError(None, name, "file is empty")
    header_line, header = numbered[0]
    columns = [cell.strip() for cell in header.split(DESCRIPTION_SEPARATOR)]
    for column in WINDOW_COLUMNS:
        if column not in columns:
            raise RawDataError(None, name, "column is missing from the header (dataset.bag."
                               "trials: windows needs Bag, Start (s), End (s))",
                               line=header_line, column=column)
    windows: dict[str, tuple[str, float, float]] = {}
    for number, line in numbered[1:]:
        cells = dict(zip(columns, (c.strip() for c in line.split(DESCRIPTION_SEPARATOR)),
                         strict=False))
        trial = cells.get("Folder name", "")
        bounds = []
        for column in WINDOW_COLUMNS[2:]:
            try:
                bounds.append(float(cells.get(column, "").replace(",", ".")))
            except ValueError:
                raise RawDataError(trial, name, f"malformed number {cells.get(column)!r} "
                                   "(expected seconds)", line=number, column=column) from None
        if not 0 <= bounds[0] < bounds[1]:
            raise RawDataError(trial, name, f"the window [{bounds[0]:g}, {bounds[1]:g}) s is "
                               "empty or starts before the bag", line=number,
                               column=WINDOW_COLUMNS[2])
        windows[trial] = (cells.get("Bag", ""), bounds[0], bounds[1])
    return windows


class BagSource:
    """Ingest's bag source (:class:`kinodyn.data.ingest.TrialSource`): finds the bags of
    ``raw_dir``, reads each trial as a :class:`~kinodyn.data.ingest.Trial` and tells the
    plausibility check's findings by bag, topic, field and stamp.

    ``topics``: feature name -> ``(topic, field path)``; ``max_age_s``, ``typestore``:
    :func:`~kinodyn.data.bags.read_bag_trial`'s; ``descriptions``: the file of the windows
    (``trials: windows``)."""

    def __init__(self, layout: FeatureLayout, topics: Mapping[str, tuple[str, str]],
                 max_age_s: float, typestore: str, trials: str = "one_per_bag",
                 descriptions: Path | None = None) -> None:
        self.layout = topic_layout(layout, topics)
        self.max_age_s = max_age_s
        self.typestore = typestore
        self.windows = read_windows(descriptions) if trials == "windows" and descriptions \
            else None
        self._paths: dict[tuple[str, str], Path] = {}
        self._stamps: dict[str, dict[str, np.ndarray]] = {}
        self._bags: dict[str, str] = {}
        self._read: dict[Path, dict[str, BagTopic]] = {}
        self._digests: dict[Path, str] = {}

    def discover(self, raw_dir: Path) -> dict[str, list[str]]:
        """Each trial id ``<day>/<trial>`` -> the split folders holding its bag."""
        if not raw_dir.is_dir():
            raise RawDataError(None, str(raw_dir), "raw data directory (of bags) does not exist")
        found: dict[str, list[str]] = {}
        for folder in SPLIT_FOLDERS:
            for trial_id, bag in self._bags_in(raw_dir / folder):
                if (folder, trial_id) in self._paths:
                    raise RawDataError(trial_id, f"{folder}/{trial_id}", "two bags of one "
                                       f"trial: {self._paths[folder, trial_id].name} and "
                                       f"{bag.name}")
                self._paths[folder, trial_id] = bag
                found.setdefault(trial_id, []).append(folder)
        if not found:
            raise RawDataError(None, str(raw_dir), f"no bags found (expected "
                               f"{'/, '.join(SPLIT_FOLDERS)}/ holding <day>/<trial>.bag, .mcap, "
                               f".db3 or a ROS 2 bag folder{self._named})")
        return dict(sorted(found.items()))

    @property
    def _named(self) -> str:
        return "" if self.windows is None else ", as the descriptions' Bag column names them"

    def _bags_in(self, folder: Path) -> list[tuple[str, Path]]:
        if self.windows is not None:
            return [(trial, folder / bag) for trial, (bag, _, _) in self.windows.items()
                    if is_bag(folder / bag)]
        return [(f"{day.name}/{bag.stem if bag.is_file() else bag.name}", bag)
                for day in sorted(p for p in folder.glob("*") if p.is_dir())
                for bag in sorted(p for p in day.iterdir() if is_bag(p))]

    def read(self, folder: str, trial_id: str) -> Trial:
        path = self._paths[folder, trial_id]
        if self.windows is None:
            trial, stamps = read_bag_trial(path, trial_id, self.layout, self.max_age_s,
                                           self.typestore)
        else:
            if path not in self._read:
                self._read[path] = read_topics(path, trial_id, self.layout, self.typestore)
            topics = self._read[path]
            origin = int(topics[self.layout.sources[0][0]].stamp_ns[0])
            _, start, end = self.windows[trial_id]
            trial, stamps = read_bag_trial(
                path, trial_id, self.layout, self.max_age_s, self.typestore,
                (origin + round(start * 1e9), origin + round(end * 1e9)), topics)
            trial = Trial(trial.trial_id, trial.seq, trial.stamp_ns, trial.features,
                          self.digest(folder, trial_id), trial.line_numbers)
        self._stamps[trial_id], self._bags[trial_id] = stamps, path.name
        return trial

    def digest(self, folder: str, trial_id: str) -> str:
        """The bag's SHA-256; with windows, of the bag's digest and the trial's window."""
        path = self._paths[folder, trial_id]
        if path not in self._digests:
            self._digests[path] = bag_digest(path)
        digest = self._digests[path]
        if self.windows is None:
            return digest
        _, start, end = self.windows[trial_id]
        return hashlib.sha256(f"{digest} {start!r} {end!r}".encode()).hexdigest()

    def check_plausible(self, rows: Any, line_numbers: dict[str, dict[str, np.ndarray]]) -> None:
        """:func:`kinodyn.data.plausibility.check_plausible` on the topic layout, its
        finding (topic, message number, field) told by bag, topic, field and stamp."""
        try:
            check_plausible(rows, self.layout, line_numbers)
        except RawDataError as error:
            trial, topic = str(error.trial), str(error.file)
            stamp = int(self._stamps[trial][topic][int(error.line or 1) - 1])
            raise BagDataError(trial, self._bags[trial], error.reason, topic=topic,
                               field=error.column, stamp_ns=stamp) from None
