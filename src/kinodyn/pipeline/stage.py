"""Running a stage: its paths from the command line (as dvc.yaml spells them), its params
from params.yaml, logging set up once, a :class:`KinodynError` as one line and exit code 1.

Every stage module is ``main(params, **paths)`` (callable in-process, e.g. from a test) and
``run_stage(main, "path", ...)`` under ``__main__``.
"""

from __future__ import annotations

import inspect
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from kinodyn.failures import ArgumentParser, run_reporting
from kinodyn.numerics import numerics_in_force, summary_line
from kinodyn.pipeline.params import Params, load_params, read_params

#: Where the stages run torch: its default device. The report and its provenance name it.
DEVICE = "cpu"
#: The variable DVC sets for every stage command it runs (``dvc.env.DVC_STAGE``).
DVC_STAGE_VARIABLE = "DVC_STAGE"
#: The shells DVC may run a stage's command with (``$SHELL -c cmd``, else ``/bin/sh -c cmd``).
SHELLS = frozenset({"sh", "dash", "bash", "zsh", "fish", "ksh", "busybox"})
#: The stages upstream of the report, whose dvc.lock entries the report's provenance records.
REPORTED_STAGES: tuple[str, ...] = ("simulate", "ingest", "scale", "encode", "label", "train",
                                    "gradcam", "trust", "explain_benchmark")


def setup_logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")


def _stat_fields(pid: int) -> list[str]:
    """``/proc/<pid>/stat`` after the command name: state, parent, ..., start time (field 22)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def dvc_process() -> int:
    """The process that runs this stage process: its parent, or its grandparent where the
    parent is the ``<shell> -c <cmd>`` DVC wraps a command in and the shell did not exec it
    (dash does not; bash does)."""
    parent = os.getppid()
    argv = Path(f"/proc/{parent}/cmdline").read_bytes().split(b"\0")
    if Path(argv[0].decode(errors="replace")).name in SHELLS and b"-c" in argv[1:]:
        return int(_stat_fields(parent)[1])
    return parent


def end_with(pid: int, signum: int, every_s: float = 0.5) -> threading.Thread:
    """Send ``signum`` to this process once process ``pid`` has ended: a daemon thread looks
    every ``every_s`` seconds (``pid`` and its start time, so a reused number is not it)."""
    try:
        started = _stat_fields(pid)[19]
    except OSError:  # it has ended already
        started = ""

    def watch() -> None:
        while True:
            try:
                fields = _stat_fields(pid)
                if fields[19] != started or fields[0] == "Z":
                    break
            except OSError:
                break
            time.sleep(every_s)
        os.kill(os.getpid(), signum)

    watcher = threading.Thread(target=watch, name=f"end-with-{pid}", daemon=True)
    watcher.start()
    return watcher


def stage_paths(description: str | None, names: Sequence[str],
                argv: Sequence[str] | None = None) -> dict[str, Path]:
    """``--<name> PATH`` for each name (all required), parsed from ``argv`` (the command line)."""
    parser = ArgumentParser(description=description)
    for name in names:
        parser.add_argument(f"--{name}", required=True, type=Path)
    return vars(parser.parse_args(argv))


def run_stage(main: Callable[..., None], *names: str, argv: Sequence[str] | None = None) -> None:
    """``main(params, **paths)`` with the paths ``--<name>`` of the command line and params.yaml
    checked and read into :class:`~kinodyn.pipeline.params.Params`; any error becomes one line
    ``stage <name>: error: ...`` and exit code 1 (:func:`kinodyn.failures.run_reporting`; the
    traceback with ``KINODYN_DEBUG=1``)."""
    setup_logging()
    if os.environ.get(DVC_STAGE_VARIABLE) and sys.platform.startswith("linux"):
        # a stage that outlived its killed `dvc repro` wrote its models into the next run's
        # folder: under DVC a stage ends with the dvc process that runs it
        end_with(dvc_process(), signal.SIGTERM)
    # what this process computes with, as the libraries report it (tests/test_numerics.py)
    logging.getLogger("kinodyn.numerics").info("%s", summary_line(numerics_in_force()))

    def run() -> None:
        paths = stage_paths(main.__doc__, names, argv)
        params: Params = read_params(load_params(validate=False))
        main(params, **paths)

    status = run_reporting(run, f"stage {Path(inspect.getfile(main)).stem}")
    if status:
        raise SystemExit(status)
