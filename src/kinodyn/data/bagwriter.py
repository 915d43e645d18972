"""Writing topic tables as ROS 1 and ROS 2 (sqlite3, MCAP) bags with ``rosbags``' writers.

The tests, the benchmark and anyone moving the authors' CSV exports to bags use it: a CSV trial
folder (:mod:`kinodyn.data.ingest`'s format) becomes one bag whose messages carry the files'
header stamps (``field.header.stamp``), ``seq`` (ROS 1 only: ROS 2 headers have none) and
values, logged at their ``%time``. Messages are built from the type store's definitions with
every field not written zero, so any stamped type with numeric fields can be written.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinodyn.data.bags import HEADER_TYPE
from kinodyn.data.ingest import read_topic
from kinodyn.names.features import FeatureLayout

#: Bag formats: a ROS 1 ``.bag``; a ROS 2 bag folder of one ``.db3`` (sqlite3) or ``.mcap``.
FORMATS: tuple[str, ...] = ("ros1", "sqlite3", "mcap")


@dataclass(frozen=True)
class TopicTable:
    """One topic's messages: ``stamp_ns``, ``receive_ns`` and ``seq`` ``(R,)`` int64,
    ``values`` field path -> ``(R,)`` float64 (``position[1]`` for an array element)."""

    topic: str
    msgtype: str
    stamp_ns: np.ndarray
    receive_ns: np.ndarray
    seq: np.ndarray
    values: Mapping[str, np.ndarray]


def _default(typestore: Any, msgtype: str) -> Any:
    """A ``msgtype`` message with every field zero, empty or blank."""
    fields = {}
    for name, (kind, detail) in typestore.fielddefs[msgtype][1]:
        kind = getattr(kind, "name", kind)
        if kind == "NAME":
            fields[name] = _default(typestore, detail)
        elif kind == "BASE":
            fields[name] = {"string": "", "float32": 0.0, "float64": 0.0, "bool": False}.get(
                detail[0], 0)
        else:  # ARRAY (fixed size) or SEQUENCE of numbers
            element = detail[0][1][0] if getattr(detail[0][0], "name", "") == "BASE" else None
            dtype = np.float64 if element in ("float64", "float32") else np.int64
            fields[name] = np.zeros(detail[1] if kind == "ARRAY" else 0, dtype=dtype)
    return typestore.types[msgtype](**fields)


def _set(message: Any, path: str, value: float) -> None:
    """Set the number at ``path`` (``wrench.force.y``, ``position[2]``), growing a sequence."""
    *parents, leaf = path.split(".")
    for part in parents:
        message = getattr(message, part)
    if "[" in leaf:
        name, index = leaf[:-1].split("[")
        array = getattr(message, name)
        if len(array) <= int(index):
            array = np.concatenate([array, np.zeros(int(index) + 1 - len(array), array.dtype)])
            setattr(message, name, array)
        array[int(index)] = value
    else:
        setattr(message, leaf, type(getattr(message, leaf))(value))


def _stamp(typestore: Any, stamp_ns: int) -> Any:
    return typestore.types["builtin_interfaces/msg/Time"](sec=stamp_ns // 1_000_000_000,
                                                          nanosec=stamp_ns % 1_000_000_000)


def write_bag(path: Path, tables: Sequence[TopicTable], fmt: str) -> Path:
    """Write ``tables`` as one bag: ``path`` is the ``.bag`` file (ros1) or the bag folder
    (sqlite3, mcap); neither may exist, the folders above are made. Messages go in
    receive-time order."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    if fmt not in FORMATS:
        raise ValueError(f"unknown bag format {fmt!r} (one of {', '.join(FORMATS)})")
    ros1 = fmt == "ros1"
    path.parent.mkdir(parents=True, exist_ok=True)
    typestore = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    writer = Writer1(path) if ros1 else Writer2(
        path, version=9, storage_plugin=StoragePlugin.SQLITE3 if fmt == "sqlite3"
        else StoragePlugin.MCAP)
    serialize = typestore.serialize_ros1 if ros1 else typestore.serialize_cdr
    with writer:
        messages = []
        for order, table in enumerate(tables):
            connection = writer.add_connection(table.topic, table.msgtype, typestore=typestore)
            # one message, changed and serialised row by row (serialising copies it)
            message = _default(typestore, table.msgtype)
            for row in range(len(table.stamp_ns)):
                header = {"stamp": _stamp(typestore, int(table.stamp_ns[row])), "frame_id": ""}
                if ros1:
                    header["seq"] = int(table.seq[row])
                message.header = typestore.types[HEADER_TYPE](**header)
                for field, values in table.values.items():
                    _set(message, field, float(values[row]))
                messages.append((int(table.receive_ns[row]), order, row, connection,
                                 serialize(message, table.msgtype)))
        for receive, _, _, connection, data in sorted(messages, key=lambda m: m[:3]):
            writer.write(connection, receive, data)
    return path


def csv_trial_tables(folder: Path, layout: FeatureLayout,
                     topics: Mapping[str, tuple[str, str]],
                     msgtypes: Mapping[str, str]) -> list[TopicTable]:
    """The topic files of a CSV trial folder as topic tables: each feature's column goes to
    its ``topics[name]`` ``(topic, field)``, each topic's messages are ``msgtypes[topic]``."""
    tables = []
    for file, columns in layout.sources:
        topic = read_topic(folder / file, folder.name, columns)
        features = [f for f in layout.features if f.file == file]
        names = {topics[f.name][0] for f in features}
        if len(names) != 1:
            raise ValueError(f"{file}'s features go to several topics: {sorted(names)}")
        name = names.pop()
        values = {topics[f.name][1]: topic.values[:, columns.index(f.column)] for f in features}
        tables.append(TopicTable(name, msgtypes[name], topic.stamp_ns, topic.time_ns,
                                 topic.seq, values))
    return tables
