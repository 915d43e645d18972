"""CI's check that a regenerated report equals the committed one, package versions aside.

``kinodyn compare-reports reports/cutting [...]`` compares every file that git
sees changed under each folder (``git diff``: the working tree against the index, which in CI
is the commit) byte for byte, with two exceptions:

- ``provenance.json`` is not compared (it names the git revision that made the report);
- the versions of Python and of the recorded packages are masked: in ``report.md`` those of
  the provenance paragraph (``…, Python 3.11.7; packages: torch 2.13.0+cpu, ….``), in
  ``metrics.json`` the ``kinodyn`` and ``torch`` entries of its ``provenance`` object. A patch
  release of a dependency thus changes no compared byte; the versions stay in the report, in
  ``metrics.json`` and in ``provenance.json``. Everything else on those lines (params hash,
  seeds, device, the package names and their order) is still compared.

That holds when the regenerated run's numerics match the committed run's (``numerics`` of
the two ``provenance.json``, :func:`kinodyn.numerics.record.numerics_differences`: the same
fingerprint, kernel capability and computing packages). When they do not (another CPU kind the
pins cannot make compute alike, another torch), one line says which numerics differ and the
folder's seed-mean F1 scores (``metrics.json``, :data:`~kinodyn.numerics.record.ACROSS_NUMERICS`)
are compared within ``diff.numerics_tolerance`` instead; its other files are not compared.

Exits 1 naming each differing file, 0 when every folder matches.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import subprocess
from pathlib import Path

from kinodyn.failures import ArgumentParser
from kinodyn.numerics.record import (
    ACROSS_NUMERICS,
    metrics_beyond,
    numerics_differences,
    numerics_of_provenance,
)
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import setup_logging
from kinodyn.tools.diff import numerics_tolerance

logger = logging.getLogger("kinodyn.compare_reports")

#: Stands for a masked version.
MASK = "<version>"
#: The report's provenance sentence with the versions: Python's, then ``name version`` pairs.
_VERSIONS = re.compile(r"^(Params SHA-256 .*, Python )(\S+)(; packages: )(.*)(\.)$")
#: The version entries of metrics.json's provenance object (written by ``write_json``).
_METRICS_VERSION = re.compile(r'^(    "(?:kinodyn|torch)": )"[^"]*"(,?)$')


def mask_report(text: str) -> str:
    """``report.md`` with the Python and package versions of its provenance line masked."""
    lines = []
    for line in text.split("\n"):
        match = _VERSIONS.match(line)
        if match:
            packages = ", ".join(f"{_package_name(entry)} {MASK}"
                                 for entry in match.group(4).split(", "))
            line = f"{match.group(1)}{MASK}{match.group(3)}{packages}{match.group(5)}"
        lines.append(line)
    return "\n".join(lines)


def _package_name(entry: str) -> str:
    """``numpy`` of ``numpy 2.4.6``, ``captum`` of ``captum not installed``."""
    if entry.endswith(" not installed"):
        return entry.removesuffix(" not installed")
    return entry.rsplit(" ", 1)[0]


def mask_metrics(text: str) -> str:
    """``metrics.json`` with the ``kinodyn`` and ``torch`` versions of ``provenance`` masked."""
    lines, inside = [], False
    for line in text.split("\n"):
        if line == '  "provenance": {':
            inside = True
        elif inside and line.startswith("  }"):
            inside = False
        elif inside:
            line = _METRICS_VERSION.sub(rf'\1"{MASK}"\2', line)
        lines.append(line)
    return "\n".join(lines)


def comparable(path: str, content: bytes) -> bytes:
    """``content`` of the report file ``path`` as compared: versions masked where they are."""
    name = Path(path).name
    if name == "report.md":
        return mask_report(content.decode("utf-8")).encode("utf-8")
    if name == "metrics.json":
        return mask_metrics(content.decode("utf-8")).encode("utf-8")
    return content


def _git(root: Path, *args: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(["git", *args], cwd=root, capture_output=True)


def differing_files(folder: str, root: Path) -> list[str]:
    """Files under ``folder`` (relative to the repository ``root``) that differ from the index,
    provenance.json excepted and versions masked."""
    listed = _git(root, "diff", "--name-only", "-z", "--", folder,
                  ":(exclude)**/provenance.json")
    if listed.returncode != 0:
        raise RuntimeError(f"git diff failed: {listed.stderr.decode().strip()}")
    differing = []
    for path in sorted(p for p in listed.stdout.decode().split("\0") if p):
        committed = _git(root, "show", f":{path}")
        current = root / path
        if committed.returncode != 0 or not current.is_file():
            differing.append(path)
        elif comparable(path, committed.stdout) != comparable(path, current.read_bytes()):
            differing.append(path)
    return differing


def committed_and_current(path: str, root: Path) -> tuple[bytes | None, bytes | None]:
    """The committed (index) and working-tree bytes of ``path`` (None where absent)."""
    committed = _git(root, "show", f":{path}")
    current = root / path
    return (committed.stdout if committed.returncode == 0 else None,
            current.read_bytes() if current.is_file() else None)


def numerics_changes(folder: str, root: Path) -> list[str]:
    """Which numerics of the regenerated run differ from the committed run's (empty: none)."""
    committed, current = committed_and_current(f"{folder}/provenance.json", root)
    return numerics_differences(numerics_of_provenance(committed),
                                numerics_of_provenance(current))


def metrics_moved(folder: str, root: Path, tolerance: float) -> list[str]:
    """The seed-mean F1 scores of ``folder/metrics.json`` that moved by more than
    ``tolerance``."""
    committed, current = committed_and_current(f"{folder}/metrics.json", root)
    if committed is None or current is None:
        return [f"{folder}/metrics.json: {'not committed' if committed is None else 'missing'}"]
    return metrics_beyond(json.loads(committed), json.loads(current), tolerance,
                          ACROSS_NUMERICS)


def compare_folder(folder: str, root: Path, tolerance: float) -> list[str]:
    """What differs in ``folder``: byte for byte when the numerics match the committed run's,
    else its metrics within ``tolerance`` (said in one line)."""
    changes = numerics_changes(folder, root)
    if not changes:
        return [f"{path} differs from the committed report after dvc repro"
                for path in differing_files(folder, root)]
    logger.warning("%s: numerics differ from the committed run's (%s): seed-mean F1 compared "
                   "within %g, other files not compared", folder, "; ".join(changes[:3])
                   + (f"; {len(changes) - 3} more" if len(changes) > 3 else ""), tolerance)
    return [f"{folder}/metrics.json: {moved} (beyond {tolerance:g})"
            for moved in metrics_moved(folder, root, tolerance)]


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn compare-reports", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+")
    parser.add_argument("--numerics-tolerance", type=float, default=None,
                        help="when the numerics differ (default: params' diff.numerics_tolerance)")
    args = parser.parse_args(argv)
    setup_logging()
    tolerance = args.numerics_tolerance
    if tolerance is None:
        tolerance = numerics_tolerance(load_params())
    status = 0
    for folder in args.folders:
        for problem in compare_folder(folder, Path.cwd(), tolerance):
            logger.error("%s", problem)
            status = 1
    return status

