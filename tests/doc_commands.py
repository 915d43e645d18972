"""The documents' commands: ``kinodyn <subcommand>`` and the module each one runs.

README.md and docs/ write every command in the form of the one console script, ``kinodyn
<subcommand> ARGS``. Where that script is not installed (it is being added in parallel), a
test runs a documented command line in its module form, ``python -m <module> ARGS``, with the
same arguments: :func:`runnable` does the translation, and only for the subcommands below.
"""

from __future__ import annotations

import re
import shutil

#: ``kinodyn <subcommand>`` -> the module ``python -m`` runs for it.
SUBCOMMANDS: dict[str, str] = {
    "config": "kinodyn.config",
    "predict": "kinodyn.predict",
    "audit": "kinodyn.audit",
    "diff": "kinodyn.diff",
    "benchmark": "kinodyn.benchmark",
    "sweep": "kinodyn.sweep",
    "sweep-report": "kinodyn.sweep_report",
    "calibrate": "kinodyn.tools.calibrate",
    "protocols": "kinodyn.tools.protocols",
    "compare-reports": "kinodyn.tools.compare_reports",
    "timed": "kinodyn.tools.timed",
    "fingerprint": "kinodyn.numerics.fingerprint",
}

# ``kinodyn`` as a command word: at the start of the line or after a shell separator
COMMAND = re.compile(r"(^|&&|\|\||;|\|)(\s*)kinodyn ([a-z][a-z-]*)(?=\s|;|$)")


def old_form(line: str) -> str:
    """``line`` with each ``kinodyn <subcommand>`` command word as ``python -m <module>``;
    an unknown subcommand is an error, not a line left to fail later."""

    def module(match: re.Match[str]) -> str:
        separator, space, sub = match.groups()
        if sub not in SUBCOMMANDS:
            raise KeyError(f"unknown kinodyn subcommand {sub!r} in {line!r}")
        return f"{separator}{space}python -m {SUBCOMMANDS[sub]}"

    return COMMAND.sub(module, line)


def runnable(line: str, path: str) -> str:
    """``line`` as written where ``kinodyn`` is on ``path``, else in its module form."""
    return line if shutil.which("kinodyn", path=path) else old_form(line)
