"""Running a stage: its paths from the command line (as dvc.yaml spells them), its params
from params.yaml, logging set up once, a :class:`KinodynError` as one line and exit code 1.

Every stage module is ``main(params, **paths)`` (callable in-process, e.g. from a test) and
``run_stage(main, "path", ...)`` under ``__main__``.
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable, Sequence
from pathlib import Path

from kinodyn.failures import ArgumentParser, run_reporting
from kinodyn.numerics import numerics_in_force, summary_line
from kinodyn.pipeline.params import Params, load_params, read_params

#: Where the stages run torch: its default device. The report and its provenance name it.
DEVICE = "cpu"
#: The stages upstream of the report, whose dvc.lock entries the report's provenance records.
REPORTED_STAGES: tuple[str, ...] = ("simulate", "ingest", "scale", "encode", "label", "train",
                                    "gradcam", "trust", "explain_benchmark")


def setup_logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")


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
    # what this process computes with, as the libraries report it (tests/test_numerics.py)
    logging.getLogger("kinodyn.numerics").info("%s", summary_line(numerics_in_force()))

    def run() -> None:
        paths = stage_paths(main.__doc__, names, argv)
        params: Params = read_params(load_params(validate=False))
        main(params, **paths)

    status = run_reporting(run, f"stage {Path(inspect.getfile(main)).stem}")
    if status:
        raise SystemExit(status)
