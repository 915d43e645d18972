"""How every command and stage ends on an error: one line and a non-zero exit.

``kinodyn <subcommand>`` (:mod:`kinodyn.cli`) and every stage (:func:`kinodyn.pipeline.stage.
run_stage`) run through :func:`run_reporting`: the project's own errors
(:class:`~kinodyn.errors.KinodynError`) already say what is wrong and where; an operating
system error names its file and reason (a full disk, a missing or unreadable file); anything
else is named by its type and message as an unexpected error. Each is one line on stderr and
exit code 1 (2 for a usage error, 130 for Ctrl-C). The traceback is shown on request:
``kinodyn --debug <subcommand>`` or the environment variable ``KINODYN_DEBUG=1`` (which also
reaches the stages that ``dvc repro`` runs).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from typing import NoReturn

from kinodyn.errors import KinodynError

DEBUG_VARIABLE = "KINODYN_DEBUG"
DEBUG_FLAG = "--debug"


def debugging() -> bool:
    """Whether tracebacks were asked for (:data:`DEBUG_VARIABLE` set, and not to 0)."""
    return os.environ.get(DEBUG_VARIABLE, "") not in ("", "0")


def one_line(error: BaseException) -> str:
    """``error`` as one line: what the project's error says, an OS error's file and reason, or
    an unexpected error's type and first message line with how to see its traceback."""
    if isinstance(error, KinodynError):
        text = str(error)
    elif isinstance(error, OSError) and error.strerror:
        where = " -> ".join(str(name) for name in (error.filename, error.filename2) if name)
        text = f"{where}: {error.strerror}" if where else error.strerror
    else:
        first = (str(error).strip().splitlines() or [""])[0]
        text = (f"unexpected {type(error).__name__}" + (f": {first}" if first else "")
                + f" (run with {DEBUG_VARIABLE}=1 for the traceback, and please report it)")
    return " ".join(text.split()) or type(error).__name__


def run_reporting(action: Callable[[], int | None], prog: str) -> int:
    """``action()``'s exit code; an exception becomes one line ``<prog>: error: ...`` on stderr
    and code 1 (130 for Ctrl-C), or is raised again when :func:`debugging`."""
    try:
        return int(action() or 0)
    except KeyboardInterrupt:
        if debugging():
            raise
        sys.stderr.write(f"{prog}: interrupted\n")
        return 130
    except Exception as error:  # noqa: BLE001 - the one place every error is reported
        if debugging():
            raise
        sys.stderr.write(f"{prog}: error: {one_line(error)}\n")
        return 1


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line (with where the help is), exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} "
                     f"({self.prog} --help shows the arguments)\n")
