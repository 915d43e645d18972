"""Running a stage: logging set up once, a :class:`KinodynError` as one line and exit code 1."""

from __future__ import annotations

import logging
from collections.abc import Callable

from kinodyn.pipeline.errors import KinodynError

#: Where the stages run torch: its default device. The report and its provenance name it.
DEVICE = "cpu"
#: The stages whose dvc.lock hashes the report's provenance records (trust's own output is not
#: among them: adding it would change every report).
REPORTED_STAGES: tuple[str, ...] = ("simulate", "ingest", "scale", "encode", "label", "train",
                                    "gradcam")


def setup_logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")


def run_stage(main: Callable[[], None]) -> None:
    """Run a stage's ``main``; a :class:`KinodynError` becomes one error line and exit code 1."""
    setup_logging()
    try:
        main()
    except KinodynError as error:
        logging.getLogger("kinodyn").error("%s", error)
        raise SystemExit(1) from None
