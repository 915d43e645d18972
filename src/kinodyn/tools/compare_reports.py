"""CI's check that a regenerated report equals the committed one, package versions aside.

``python -m kinodyn.tools.compare_reports reports/cutting [...]`` compares every file that git
sees changed under each folder (``git diff``: the working tree against the index, which in CI
is the commit) byte for byte, with two exceptions:

- ``provenance.json`` is not compared (it names the git revision that made the report);
- the versions of Python and of the recorded packages are masked: in ``report.md`` those of
  the provenance paragraph (``…, Python 3.11.7; packages: torch 2.13.0+cpu, ….``), in
  ``metrics.json`` the ``kinodyn`` and ``torch`` entries of its ``provenance`` object. A patch
  release of a dependency thus changes no compared byte; the versions stay in the report, in
  ``metrics.json`` and in ``provenance.json``. Everything else on those lines (params hash,
  seeds, device, the package names and their order) is still compared.

Exits 1 naming each differing file, 0 when every folder matches.
"""

from __future__ import annotations

import argparse
import logging
import re
import subprocess
from pathlib import Path

from kinodyn.pipeline.stage import setup_logging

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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+")
    args = parser.parse_args(argv)
    setup_logging()
    status = 0
    for folder in args.folders:
        for path in differing_files(folder, Path.cwd()):
            logger.error("%s differs from the committed report after dvc repro", path)
            status = 1
    return status


if __name__ == "__main__":
    raise SystemExit(main())
