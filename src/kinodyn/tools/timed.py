"""Time one whole command and record its wall time in ``reports/benchmark.json``.

``kinodyn timed "colormap sweep" -- kinodyn sweep --multirun ...``
runs the command as it is (its output shown), and only when it exits 0 adds (or replaces) the
row ``colormap sweep`` with the seconds it took, the command itself, the machine's cores and
its load when the command started (a shared machine's timing says so). The benchmark
(:mod:`kinodyn.tools.benchmark`) keeps these rows when it rewrites the file. Exit: the
command's own status.
"""

from __future__ import annotations

import logging
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from kinodyn.failures import ArgumentParser
from kinodyn.pipeline.artifacts import read_json, write_json
from kinodyn.tools.measure import info_row

logger = logging.getLogger("kinodyn.timed")


def merge_row(path: Path, row: dict[str, Any]) -> None:
    """``path``'s results with ``row`` in place of the row of the same measurement (appended
    when there is none); a missing file starts with no machine facts."""
    payload = read_json(path) if path.exists() else {"machine": {}, "results": []}
    results = [r for r in payload["results"] if r["measurement"] != row["measurement"]]
    payload["results"] = [*results, row]
    write_json(path, payload)


def timed_row(name: str, command: list[str], seconds: float, load: float) -> dict[str, Any]:
    """The row of one timed command (no target: a measurement to compare runs with)."""
    row = info_row(name, seconds, "s", f"{os.cpu_count()} cores, 1-minute load {load:.1f} "
                   "at the start")
    row["command"] = shlex.join(command)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn timed", description=__doc__,
                                     usage="%(prog)s NAME [--out PATH] -- COMMAND ...")
    parser.add_argument("name", help="the measurement's name in benchmark.json")
    parser.add_argument("--out", type=Path, default=Path("reports/benchmark.json"))
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv or argv.index("--") == len(argv) - 1:
        parser.parse_args([a for a in argv if a != "--"])  # answers --help
        parser.error("give the command after --")
    split = argv.index("--")
    args, command = parser.parse_args(argv[:split]), argv[split + 1:]
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    load = os.getloadavg()[0]
    started = time.perf_counter()
    status = subprocess.run(command, check=False).returncode
    seconds = time.perf_counter() - started
    if status != 0:
        logger.error("%s exited %d after %.0f s: nothing recorded", command[0], status, seconds)
        return status
    merge_row(args.out, timed_row(args.name, command, seconds, load))
    logger.info("%s: %.0f s, recorded in %s", args.name, seconds, args.out)
    return 0

