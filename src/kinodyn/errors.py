"""The project's own errors: each says what is wrong and where."""

from __future__ import annotations


class KinodynError(Exception):
    """Base class of every error the pipeline raises on purpose."""


class RawDataError(KinodynError, ValueError):
    """Raw robot data that cannot be used, located by trial, file, line and column.

    ``line`` is 1-based, as an editor shows it; ``None`` where the problem is the whole file.
    """

    def __init__(
        self,
        trial: str | None,
        file: str | None,
        reason: str,
        line: int | None = None,
        column: str | None = None,
    ) -> None:
        self.trial = trial
        self.file = file
        self.line = line
        self.column = column
        self.reason = reason
        where = []
        if trial is not None:
            where.append(f"trial {trial}")
        if file is not None:
            where.append(file)
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column '{column}'")
        super().__init__(f"{', '.join(where)}: {reason}" if where else reason)


class ConfigError(KinodynError, ValueError):
    """A parameter value that is rejected before any computation starts."""


class ArtifactError(KinodynError, ValueError):
    """A pipeline artifact that is not what it claims to be (and is therefore not read)."""
