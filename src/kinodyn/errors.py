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


class BagDataError(RawDataError):
    """A ROS bag that cannot be used, located by trial, bag, topic, field and header stamp
    (the bag counterpart of a file's line and column; ``stamp_ns`` in nanoseconds)."""

    def __init__(
        self,
        trial: str | None,
        bag: str,
        reason: str,
        topic: str | None = None,
        field: str | None = None,
        stamp_ns: int | None = None,
    ) -> None:
        super().__init__(trial, bag, reason, column=field)
        self.topic = topic
        self.field = field
        self.stamp_ns = stamp_ns
        where = [f"trial {trial}"] if trial is not None else []
        where.append(f"bag {bag}")
        if topic is not None:
            where.append(f"topic {topic}")
        if field is not None:
            where.append(f"field '{field}'")
        if stamp_ns is not None:
            where.append(f"stamp {stamp_ns}")
        self.args = (f"{', '.join(where)}: {reason}",)
