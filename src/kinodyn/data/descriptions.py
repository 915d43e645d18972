"""The descriptions file of a raw dataset: one ``;``-separated row of metadata per trial.

Object names are compared in Unicode NFC form (:func:`object_name`): a name typed on one system
decomposed (``é`` as ``e`` + U+0301) is the same name as its composed form, which looks alike.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from kinodyn.data.rawformat import (
    DESCRIPTION_COLUMNS,
    DESCRIPTION_SEPARATOR,
    GET_DATA_HINT,
    REQUIRED_DESCRIPTION_COLUMNS,
)
from kinodyn.errors import RawDataError

_DECIMAL_COMMA_NUMBER = re.compile(r"[+-]?[0-9]+(?:[.,][0-9]+)?(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")


def object_name(name: str) -> str:
    """``name`` in Unicode NFC form, the form every object name is compared and kept in."""
    return unicodedata.normalize("NFC", name)


def read_descriptions(path: Path, objects: Sequence[str]) -> pd.DataFrame:
    """Parse ``dataset_descriptions.csv`` (``;``-separated, decimal commas, CRLF).

    Returns one row per described trial with columns trial, Ka, duration_s, sawing_range_m,
    repetitions, z_step_m, object. ``Folder name`` (``<day>/<trial>``) and ``Object`` (one of
    ``objects``) are required; the other columns are optional (None where the file lacks them).
    A column named twice in the header is refused (which one would count?); objects are
    compared and returned in NFC form (:func:`object_name`).
    """
    name = path.name
    if not path.is_file():
        raise RawDataError(None, name, f"descriptions file is missing at {path}; {GET_DATA_HINT}")
    raw = path.read_bytes()
    try:
        lines = raw.decode("utf-8-sig").splitlines()
    except UnicodeDecodeError as error:
        raise RawDataError(None, name, "is not UTF-8 text",
                           line=raw[: error.start].count(b"\n") + 1) from None
    numbered = [(number, line) for number, line in enumerate(lines, start=1) if line.strip()]
    if not numbered:
        raise RawDataError(None, name, "file is empty")
    header_line, header = numbered[0]
    columns = [cell.strip() for cell in header.split(DESCRIPTION_SEPARATOR)]
    duplicated = sorted({column for column in columns if columns.count(column) > 1})
    if duplicated:  # the trial files' wording (kinodyn.data.ingest)
        raise RawDataError(None, name, "column name appears more than once in the header",
                           line=header_line, column=duplicated[0])
    objects = [object_name(o) for o in objects]
    for column in REQUIRED_DESCRIPTION_COLUMNS:
        if column not in columns:
            raise RawDataError(None, name, "column is missing from the header",
                               line=header_line, column=column)
    records = []
    for number, line in numbered[1:]:
        cells = [cell.strip() for cell in line.split(DESCRIPTION_SEPARATOR)]
        if len(cells) != len(columns):
            raise RawDataError(None, name, f"row has {len(cells)} fields, the header "
                               f"{len(columns)}", line=number)
        records.append(_description_record(dict(zip(columns, cells, strict=True)), objects,
                                           name, number))
    frame = pd.DataFrame.from_records(records, columns=list(DESCRIPTION_COLUMNS.values()))
    duplicated = frame["trial"].duplicated()
    if duplicated.any():
        trial = frame.loc[duplicated, "trial"].iloc[0]
        raise RawDataError(trial, name, "trial is described twice")
    return frame


def _description_record(row: dict[str, str], objects: Sequence[str], name: str,
                        number: int) -> dict[str, object]:
    """One description row (header column -> cell) read into its typed record; an optional
    column the file lacks is None."""
    record: dict[str, object] = {}
    for column, key in DESCRIPTION_COLUMNS.items():
        if column not in row:
            record[key] = None
            continue
        cell = row[column]
        if key == "trial":
            record[key] = cell
        elif key == "object":
            cell = object_name(cell)
            if cell not in objects:
                raise RawDataError(row["Folder name"], name,
                                   f"unknown object {cell!r} (known: {', '.join(objects)})",
                                   line=number, column=column)
            record[key] = cell
        else:
            pattern = _INTEGER if key == "repetitions" else _DECIMAL_COMMA_NUMBER
            if not pattern.fullmatch(cell):
                expected = "an integer" if key == "repetitions" else "a number"
                raise RawDataError(row["Folder name"], name,
                                   f"malformed number {cell!r} (expected {expected})",
                                   line=number, column=column)
            value = float(cell.replace(",", "."))
            record[key] = int(value) if key == "repetitions" else value
    return record
