"""ROS 1 and ROS 2 bags (sqlite3 and MCAP) read as trials, through ``rosbags``' AnyReader.

A bag is a ROS 1 ``.bag`` file, a ROS 2 bag folder (``metadata.yaml`` beside its ``.db3`` or
``.mcap`` files) or a bare ROS 2 ``.mcap`` / ``.db3`` file; which bags hold which trials (one
per bag, or time windows) is :mod:`kinodyn.data.bagsource`'s. ``dataset.bag.topics`` says
where each feature is: a topic and a field path in its message (``wrench.force.y``; an
element of an array as ``position[0]``).

**The clock: header stamps.** Every topic is read on its messages' ``header.stamp``, the time
the publisher gave the measurement; the bag's receive (log) time adds the transport's and the
recorder's delays and orders the messages of one control cycle differently from run to run (in
the authors' cutting exports, ``%time`` of forces.txt runs from 0.26 ms before to 5 ms after
positions.txt's on the same row). The CSV path's rows carry ``field.header.stamp`` as well.

**The alignment rule.** The rows are those of the *reference topic*, the topic of the first
feature (as the CSV path's rows are its first file's). Row ``i`` stands for the interval from
its stamp ``t_i`` to the next reference stamp ``t_{i+1}`` (the last row: to ``t_last +
max_age``); each other topic gives row ``i`` its latest sample stamped before the interval's
end, i.e. the value a listener holds when the next reference message arrives. A sample
older than ``max_age`` at ``t_i`` (``t_i - s > dataset.bag.max_age_s``: the topic stopped or
has a gap) stops ingest; the first rows, before every topic has published, are left out (a
log line says how many). For topics already row-aligned, as the authors' exports are (one
message per topic per cycle, stamped in the cycle's order a few hundred microseconds apart,
while cycles are 1 to 24 ms apart), row ``i`` gets each topic's ``i``-th message: exactly what
the CSV path reads. The rule was checked on every row of the 44 real trials (their 88 folders,
487,892 row pairs: none differs); "last sample at or before ``t_i``" would take the previous cycle's
message on every row (the other topics are stamped after the reference), "nearest sample"
misses 2 rows, and this rule on receive stamps 70.

ROS 1 headers carry ``seq``, which becomes the rows' ``seq`` (a gap is warned of as on the CSV
path); ROS 2 headers have none, and the rows' ``seq`` is the reference message's number in
the bag, from 0. Every defect is one :class:`~kinodyn.errors.BagDataError` line naming the
trial, bag, topic, field and stamp.
"""

from __future__ import annotations

import hashlib
import logging
import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from kinodyn.data.ingest import Trial
from kinodyn.data.plausibility import warn_seq_gaps
from kinodyn.data.rawformat import backwards_reason, cell_reason
from kinodyn.errors import BagDataError, KinodynError
from kinodyn.names.features import FeatureLayout

logger = logging.getLogger("kinodyn.data.ingest")

#: File suffixes of a bag that is one file (ROS 1; a bare ROS 2 storage file).
BAG_SUFFIXES: tuple[str, ...] = (".bag", ".mcap", ".db3")
#: The numeric base types a field path may end on.
NUMERIC_TYPES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8",
                           "int16", "uint16", "int32", "uint32", "int64", "uint64"})
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[([0-9]+)\])?")
HEADER_TYPE = "std_msgs/msg/Header"


def topic_layout(layout: FeatureLayout, topics: Mapping[str, tuple[str, str]]) -> FeatureLayout:
    """``layout`` with each feature's file the topic and its column the field path it is read
    from (``topics``: feature name -> ``(topic, field)``), so that :attr:`FeatureLayout.sources`
    lists the topics (reference first) and their fields, and two features reading one field
    are refused as two reading one column."""
    return FeatureLayout(tuple(replace(f, file=topics[f.name][0], column=topics[f.name][1])
                               for f in layout.features))


def is_bag(path: Path) -> bool:
    """A ROS 1 bag, a ROS 2 storage file or a ROS 2 bag folder."""
    return (path.is_file() and path.suffix in BAG_SUFFIXES) or (
        path.is_dir() and (path / "metadata.yaml").is_file())


def bag_digest(path: Path) -> str:
    """SHA-256 over the bag's bytes (a folder: each file's relative name and bytes, sorted)."""
    digest = hashlib.sha256()
    for file in sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]:
        digest.update(file.relative_to(path).as_posix().encode() if path.is_dir() else b"")
        digest.update(file.read_bytes())
    return digest.hexdigest()


# -- field paths ----------------------------------------------------------------------------

Getter = Callable[[Any], Any]


def field_getter(fielddefs: Mapping[str, Any], msgtype: str, path: str) -> Getter:
    """A function reading the numeric field at ``path`` of a ``msgtype`` message; ValueError
    with the reason where ``path`` does not name a number in the type's definition."""
    steps: list[tuple[str, int | None]] = []
    current: str | None = msgtype
    parts = path.split(".")
    for number, part in enumerate(parts):
        match = _PART.fullmatch(part)
        if match is None or current is None:
            raise ValueError(f"field path {path!r} goes past a number at {part!r}")
        name, index = match.group(1), match.group(2)
        fields = dict(fielddefs[current][1])
        if name not in fields:
            raise ValueError(f"field path {path!r} does not exist in {msgtype}: {current} has "
                             f"{', '.join(fields) or 'no fields'}")
        kind, detail = fields[name]
        kind = getattr(kind, "name", kind)
        if kind in ("ARRAY", "SEQUENCE"):
            if index is None:
                raise ValueError(f"field path {path!r}: {name} is an array; name one element, "
                                 f"e.g. {name}[0]")
            kind, detail = detail[0]
            kind = getattr(kind, "name", kind)
        elif index is not None:
            raise ValueError(f"field path {path!r}: {name} is not an array")
        steps.append((name, None if index is None else int(index)))
        if kind == "NAME":
            current = detail
        elif kind == "BASE" and detail[0] in NUMERIC_TYPES:
            current = None
        else:
            raise ValueError(f"field path {path!r}: {name} is {detail[0]}, not a number")
        if current is None and number != len(parts) - 1:
            raise ValueError(f"field path {path!r} goes past the number {name}")
    if current is not None:
        raise ValueError(f"field path {path!r} ends on a {current} message, not a number")

    if all(index is None for _, index in steps):  # C speed for the common case
        return operator.attrgetter(".".join(name for name, _ in steps))

    def get(message: Any) -> Any:
        for name, index in steps:
            message = getattr(message, name)
            if index is not None:
                message = message[index]
        return message

    return get


# -- reading --------------------------------------------------------------------------------

@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag: ``stamp_ns`` ``(S,)`` int64 header stamps, ``values`` ``(S, K)``
    float64 (one column per field), ``seq`` ``(S,)`` int64 (ROS 1) or None (ROS 2)."""

    stamp_ns: np.ndarray
    values: np.ndarray
    seq: np.ndarray | None


def _typestore(name: str) -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores(name))


def read_topics(path: Path, trial_id: str, layout: FeatureLayout,
                typestore: str) -> dict[str, BagTopic]:
    """Every topic of ``layout`` (a :func:`topic_layout`) read from one bag, in one pass.

    ``typestore`` (a ``rosbags.typesys.Stores`` value) gives the message types a bag without
    definitions (older ROS 2 bags) is read with; ROS 1 and newer ROS 2 bags carry their own.
    """
    from rosbags.highlevel import AnyReader

    name = path.name
    try:
        with AnyReader([path], default_typestore=_typestore(typestore)) as reader:
            collectors = [_Collector(reader, name, trial_id, topic, fields)
                          for topic, fields in layout.sources]
            by_connection = {c.id: collector for collector in collectors
                             for c in collector.connections}
            connections = [c for collector in collectors for c in collector.connections]
            for connection, _, data in reader.messages(connections=connections):
                by_connection[connection.id].add(reader.deserialize(data, connection.msgtype))
            return {collector.topic: collector.result() for collector in collectors}
    except KinodynError:
        raise
    except Exception as error:  # rosbags, sqlite3, mcap and struct each raise their own
        reason = " ".join(str(error).split()) or type(error).__name__
        raise BagDataError(trial_id, name, f"cannot be read as a ROS bag (truncated or "
                           f"corrupt?): {type(error).__name__}: {reason[:200]}") from None


class _Collector:
    """One topic's messages as they come: its type and field paths checked first, then each
    message's header stamp, ``seq`` (ROS 1) and field values gathered, and checked at the end
    (stamps that go backwards, values that are not finite: the first of each)."""

    def __init__(self, reader: Any, bag: str, trial: str, topic: str,
                 fields: tuple[str, ...]) -> None:
        self.bag, self.trial, self.topic, self.fields = bag, trial, topic, fields
        self.connections = [c for c in reader.connections if c.topic == topic]
        if not self.connections:
            raise BagDataError(trial, bag, f"topic is missing (the bag has "
                               f"{', '.join(sorted(reader.topics)) or 'no topics'})",
                               topic=topic)
        msgtype = self.connections[0].msgtype
        fielddefs = reader.typestore.fielddefs
        if msgtype not in fielddefs:
            raise BagDataError(trial, bag, f"unknown message type {msgtype} (the bag has no "
                               "definition of it and dataset.bag.typestore none)", topic=topic)
        header = dict(fielddefs[msgtype][1]).get("header")
        if header is None or header[1] != HEADER_TYPE:
            raise BagDataError(trial, bag, f"message type {msgtype} has no std_msgs/Header: "
                               "rows are aligned on header stamps, so map a stamped type",
                               topic=topic)
        self.getters = []
        for path in fields:
            try:
                self.getters.append(field_getter(fielddefs, msgtype, path))
            except ValueError as error:
                raise BagDataError(trial, bag, str(error), topic=topic, field=path) from None
        self.ros1 = "seq" in dict(fielddefs[HEADER_TYPE][1])
        self.stamps: list[int] = []
        self.seqs: list[int] = []
        self.rows: list[list[float]] = []

    def add(self, message: Any) -> None:
        stamp = message.header.stamp
        self.stamps.append(stamp.sec * 1_000_000_000 + stamp.nanosec)
        if self.ros1:
            self.seqs.append(message.header.seq)
        try:
            self.rows.append([float(get(message)) for get in self.getters])
        except IndexError:
            path = next(p for p, get in zip(self.fields, self.getters, strict=True)
                        if not _has(get, message))
            raise BagDataError(self.trial, self.bag, "array element is missing from this "
                               "message", topic=self.topic, field=path,
                               stamp_ns=self.stamps[-1]) from None

    def result(self) -> BagTopic:
        if not self.stamps:
            raise BagDataError(self.trial, self.bag, "topic has no messages", topic=self.topic)
        stamps = np.array(self.stamps, dtype=np.int64)
        values = np.array(self.rows, dtype=np.float64).reshape(len(self.rows), len(self.fields))
        backwards = np.flatnonzero(np.diff(stamps) < 0)
        if backwards.size:
            row = int(backwards[0]) + 1
            raise BagDataError(self.trial, self.bag, f"header "
                               f"{backwards_reason(stamps[row], stamps[row - 1])}",
                               topic=self.topic, stamp_ns=int(stamps[row]))
        bad = np.argwhere(~np.isfinite(values))
        if bad.size:
            row, column = (int(i) for i in bad[0])
            raise BagDataError(self.trial, self.bag, cell_reason(str(values[row, column]), False),
                               topic=self.topic, field=self.fields[column],
                               stamp_ns=int(stamps[row]))
        return BagTopic(stamps, values, np.array(self.seqs, dtype=np.int64) if self.ros1
                        else None)


def _has(get: Getter, message: Any) -> bool:
    try:
        get(message)
    except IndexError:
        return False
    return True


# -- alignment ------------------------------------------------------------------------------

def align(reference_ns: np.ndarray, other_ns: np.ndarray, max_age_ns: int) -> np.ndarray:
    """For each reference row ``(R,)``, the index into ``other_ns`` ``(S,)`` (sorted) of the
    latest sample stamped before the next reference stamp (the last row: before ``t_last +
    max_age_ns``); -1 where there is none yet. The module doc states the rule and why."""
    ends = np.empty_like(reference_ns)
    ends[:-1] = reference_ns[1:]
    ends[-1] = reference_ns[-1] + max_age_ns
    return np.searchsorted(other_ns, ends, side="left").astype(np.int64) - 1


def read_bag_trial(path: Path, trial_id: str, layout: FeatureLayout, max_age_s: float,
                   typestore: str, window_ns: tuple[int, int] | None = None,
                   topics: dict[str, BagTopic] | None = None,
                   ) -> tuple[Trial, dict[str, np.ndarray]]:
    """One bag's aligned rows as ingest's :class:`~kinodyn.data.ingest.Trial` (``layout``: a
    :func:`topic_layout`; ``line_numbers``: per topic, the 1-based message number each row
    takes), and per topic the header stamps ``(S,)`` of its messages.

    ``window_ns``: only the reference rows stamped in ``[start, end)`` (a trial cut from a
    longer bag; a row's interval still ends at the next reference message, in the window or
    not). ``topics``: the bag's :func:`read_topics`, when read already."""
    topics = topics if topics is not None else read_topics(path, trial_id, layout, typestore)
    names = [topic for topic, _ in layout.sources]
    reference = topics[names[0]]
    max_age_ns = round(max_age_s * 1e9)
    rows = np.arange(len(reference.stamp_ns), dtype=np.int64)
    if window_ns is not None:
        rows = rows[(reference.stamp_ns >= window_ns[0]) & (reference.stamp_ns < window_ns[1])]
        if not rows.size:
            raise BagDataError(trial_id, path.name, f"no message of the reference topic in the "
                               f"trial's window [{window_ns[0]}, {window_ns[1]}) ns",
                               topic=names[0])
    chosen = {names[0]: rows}
    for topic in names[1:]:
        chosen[topic] = align(reference.stamp_ns, topics[topic].stamp_ns, max_age_ns)[rows]
    first = max(int(np.argmax(index >= 0)) if index[-1] >= 0 else len(index)
                for index in chosen.values())
    if first == len(rows):
        late = next(t for t in names if chosen[t][-1] < 0)
        raise BagDataError(trial_id, path.name, f"no sample before the reference topic "
                           f"{names[0]}'s last row", topic=late)
    if first:
        logger.info("trial %s, %s: the first %d row(s) of %s are left out, before every topic "
                    "has published", trial_id, path.name, first, names[0])
    chosen = {topic: index[first:] for topic, index in chosen.items()}
    stamps = reference.stamp_ns[chosen[names[0]]]
    for topic in names[1:]:
        index = chosen[topic]
        age = stamps - topics[topic].stamp_ns[index]
        stale = np.flatnonzero(age > max_age_ns)
        if stale.size:
            row = int(stale[0])
            raise BagDataError(
                trial_id, path.name, f"the topic's latest sample is {age[row] / 1e9:.4g} s old "
                f"(stamped {topics[topic].stamp_ns[index[row]]}), more than dataset.bag."
                f"max_age_s = {max_age_s:g}: a gap in the topic", topic=topic,
                stamp_ns=int(stamps[row]))
    features = np.concatenate([topics[t].values[chosen[t]] for t in names], axis=1)
    features = features[:, list(layout.source_rows)]
    lines = {topic: index + 1 for topic, index in chosen.items()}
    if reference.seq is not None:
        seq = reference.seq[chosen[names[0]]]
        warn_seq_gaps(trial_id, f"{path.name} {names[0]}", seq, lines[names[0]])
    else:
        seq = chosen[names[0]].copy()
    trial = Trial(trial_id, seq, stamps, np.ascontiguousarray(features), bag_digest(path),
                  lines)
    return trial, {topic: topics[topic].stamp_ns for topic in names}
