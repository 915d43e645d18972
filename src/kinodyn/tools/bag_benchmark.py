"""Read speed of the bag source against the CSV reader, side by side in one run:
``kinodyn benchmark --bags [--bag-trial FOLDER] [--repeats N]``.

One real trial (by default the cutting trial of median length) is written as a ROS 1 bag, a
ROS 2 sqlite3 bag and a ROS 2 MCAP bag (:mod:`kinodyn.data.bagwriter`, the guide's Franka
topics); then, in turns, the CSV reader (:func:`kinodyn.data.ingest.read_trial`) and the bag
reader (:func:`kinodyn.data.bags.read_bag_trial`: open, deserialise, align) read it, each
``repeats`` times. Printed: rows per second (the trial's rows / the median wall time) and
messages per second, per reader; each bag's rows are checked equal to the CSV ones first.
"""

from __future__ import annotations

import logging
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kinodyn.data.bags import read_bag_trial, topic_layout
from kinodyn.data.bagwriter import FORMATS, csv_trial_tables, write_bag
from kinodyn.data.ingest import read_trial
from kinodyn.names.features import PAPER_FEATURES

logger = logging.getLogger("kinodyn.bag_benchmark")

#: The guide's Franka topics (docs/own-data.md) and their message types.
TOPICS: dict[str, tuple[str, str]] = {
    f"{kind}_{axis}": (topic, f"{prefix}.{axis}")
    for kind, topic, prefix in (("p", "/cartesian_pose", "pose.position"),
                                ("F", "/franka_state_controller/F_ext", "wrench.force"),
                                ("u", "/cutting_controller/f_ref", "vector"))
    for axis in ("x", "y", "z")}
TYPES = {"/cartesian_pose": "geometry_msgs/msg/PoseStamped",
         "/franka_state_controller/F_ext": "geometry_msgs/msg/WrenchStamped",
         "/cutting_controller/f_ref": "geometry_msgs/msg/Vector3Stamped"}


def median_trial(raw_dir: Path) -> Path:
    """The trial folder of ``raw_dir``'s train/ with the median number of rows."""
    folders = sorted(raw_dir.glob("train/*/*"))
    if not folders:
        raise SystemExit(f"no trial folders under {raw_dir}/train (give --trial)")
    lengths = [sum(1 for _ in (f / "positions.txt").open()) for f in folders]
    return folders[int(np.argsort(lengths)[len(lengths) // 2])]


def timed(function: Callable[[], Any], repeats: int) -> float:
    """Median wall seconds of ``repeats`` calls."""
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds)


def run(folder: Path, repeats: int, work: Path) -> list[dict[str, Any]]:
    """One row per reader: rows, messages, median seconds, rows/s, messages/s."""
    layout = topic_layout(PAPER_FEATURES, TOPICS)
    csv = read_trial(folder, folder.name, PAPER_FEATURES)
    tables = csv_trial_tables(folder, PAPER_FEATURES, TOPICS, TYPES)
    bags = {fmt: write_bag(work / ("trial.bag" if fmt == "ros1" else fmt), tables, fmt)
            for fmt in FORMATS}
    readers: dict[str, Callable[[], Any]] = {
        "csv": lambda: read_trial(folder, folder.name, PAPER_FEATURES)}
    for fmt, path in bags.items():
        trial, _ = read_bag_trial(path, folder.name, layout, 0.05, "ros2_humble")
        if not np.array_equal(trial.features, csv.features):
            raise SystemExit(f"the {fmt} bag's rows differ from the CSV rows")
        readers[fmt] = lambda path=path: read_bag_trial(path, folder.name, layout, 0.05,
                                                        "ros2_humble")
    for reader in readers.values():  # warm: imports, type stores, page cache
        reader()
    seconds: dict[str, list[float]] = {name: [] for name in readers}
    for _ in range(repeats):  # in turns, so that a slow moment of the machine hits all alike
        for name, reader in readers.items():
            seconds[name].append(timed(reader, 1))
    rows, messages = len(csv.seq), len(csv.seq) * len(tables)
    return [{"reader": name, "rows": rows, "messages": messages,
             "seconds": statistics.median(times), "rows_per_s": rows / statistics.median(times),
             "messages_per_s": messages / statistics.median(times)}
            for name, times in seconds.items()]


def bag_benchmark(raw_dir: Path, repeats: int, trial: Path | None = None) -> list[dict[str, Any]]:
    """Run :func:`run` on ``trial`` (default: the median train trial of ``raw_dir``) and log
    one line per reader; returns the rows."""
    folder = trial or median_trial(raw_dir)
    with tempfile.TemporaryDirectory() as work:
        results = run(folder, repeats, Path(work))
    logger.info("trial %s: %d rows, 3 topics; %s, Python %s; median of %d", folder,
                results[0]["rows"], platform.processor() or platform.machine(),
                platform.python_version(), repeats)
    csv_speed = results[0]["rows_per_s"]
    for result in results:
        logger.info("%-8s %8.1f ms  %10.0f rows/s  %10.0f messages/s  (%.2f x the CSV reader)",
                    result["reader"], result["seconds"] * 1e3, result["rows_per_s"],
                    result["messages_per_s"], result["rows_per_s"] / csv_speed)
    return results
