"""``kinodyn``: the project's one command line, a subcommand per tool.

``kinodyn --help`` lists the subcommands, ``kinodyn <subcommand> --help`` one's arguments. The
pipeline's stages are not here: ``dvc repro`` runs them (``python -m stages.<name>``, dvc.yaml).
Each subcommand's module is imported only when it runs, so ``kinodyn config`` does not load
torch. Importing :mod:`kinodyn` first pins the numerics (:mod:`kinodyn.numerics`), so every
subcommand computes as the stages do.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from kinodyn.failures import DEBUG_FLAG, DEBUG_VARIABLE, run_reporting


@dataclass(frozen=True)
class Subcommand:
    """``kinodyn <name>`` runs ``<module>.main(argv)``; ``summary`` is its line in the help."""

    name: str
    module: str
    summary: str


SUBCOMMANDS: tuple[Subcommand, ...] = (
    Subcommand("config", "kinodyn.config",
               "compose conf/ with Hydra overrides, check it and write params.yaml"),
    Subcommand("predict", "kinodyn.online.cli",
               "a trained run on new trial folders: P(C = 1), class and main feature per block"),
    Subcommand("audit", "kinodyn.tools.audit",
               "check that a report leads back to its run (code, config, data; --reproduce)"),
    Subcommand("diff", "kinodyn.tools.diff",
               "compare the metrics of two revisions (or a revision and the workspace)"),
    Subcommand("compare-reports", "kinodyn.tools.compare_reports",
               "a regenerated report folder against the committed one (CI's check)"),
    Subcommand("sweep", "kinodyn.tools.sweep",
               "Hydra multirun: each job one DVC experiment with the job's overrides"),
    Subcommand("sweep-report", "kinodyn.tools.sweep_report",
               "the colormap and horizon sweep report from DVC experiments"),
    Subcommand("benchmark", "kinodyn.tools.benchmark",
               "time training, inference, online latency and the pipeline"),
    Subcommand("timed", "kinodyn.tools.timed",
               "time one whole command and record it in reports/benchmark.json"),
    Subcommand("protocols", "kinodyn.tools.protocols",
               "Table I's models under each training protocol (train.selection)"),
    Subcommand("calibrate", "kinodyn.tools.calibrate",
               "fit the simulated robot (Kp, delay, sensor noise) on the real cutting trials"),
    Subcommand("fingerprint", "kinodyn.numerics.fingerprint",
               "digests of fixed workloads: does this machine compute like the reference?"),
)
BY_NAME: dict[str, Subcommand] = {sub.name: sub for sub in SUBCOMMANDS}


def usage() -> str:
    """The text of ``kinodyn --help``: every subcommand with its summary."""
    width = max(len(sub.name) for sub in SUBCOMMANDS)
    lines = ["usage: kinodyn <subcommand> [ARGS ...]   (kinodyn <subcommand> --help for its "
             "arguments)", "", "subcommands:"]
    lines += [f"  {sub.name:<{width}}  {sub.summary}" for sub in SUBCOMMANDS]
    lines += ["", "The pipeline itself: dvc repro (its stages: dvc.yaml).",
              f"{DEBUG_FLAG} (or {DEBUG_VARIABLE}=1): an error's traceback, not one line."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``kinodyn [--debug] <subcommand> ARGS``; 0 on success, the subcommand's code
    otherwise, 2 for an unknown subcommand. Any error ends in one line and a non-zero code
    (:func:`kinodyn.failures.run_reporting`); ``--debug`` (anywhere among the arguments) shows
    its traceback instead, as ``KINODYN_DEBUG=1`` does, for the stages ``dvc`` runs too."""
    args = list(sys.argv[1:] if argv is None else argv)
    if DEBUG_FLAG in args:
        args = [arg for arg in args if arg != DEBUG_FLAG]
        os.environ[DEBUG_VARIABLE] = "1"
    if not args or args[0] in ("-h", "--help"):
        sys.stdout.write(usage())
        return 0 if args else 2
    sub = BY_NAME.get(args[0])
    if sub is None:
        sys.stderr.write(f"kinodyn: unknown subcommand {args[0]!r} (kinodyn --help lists them: "
                         f"{', '.join(BY_NAME)})\n")
        return 2
    return run_reporting(lambda: importlib.import_module(sub.module).main(args[1:]),
                         f"kinodyn {sub.name}")


if __name__ == "__main__":
    raise SystemExit(main())
