"""Reading the authors' raw trial files (``rostopic echo -p`` CSV exports) into tables.

A trial is a folder ``<day>/<trial>`` holding one topic file per source of its features
(:mod:`kinodyn.names.features`; the paper's are ``positions.txt``, ``forces.txt`` and
``f_ref.txt``), whose rows are the same timesteps (same ``field.header.seq`` on every row). The
paper's nine features, in image-row order, are p_x, p_y, p_z, F_x, F_y, F_z, u_x, u_y, u_z
(docs/pipeline.md item 1). Every defect stops reading with a
:class:`~kinodyn.errors.RawDataError` naming the trial, the file, the 1-based line and,
where it applies, the column.

Two checks look at the values themselves (:mod:`kinodyn.data.plausibility`). A cell far
outside what the data of every trial spans (more than 1000 x the 99.9th percentile of the
feature's absolute deviation from its median, its group's where its own is 0, or outside the
feature's configured ``bounds``) stops ingest, as a force of 1e308 N would otherwise squash
that feature's scale for every image. A gap in ``field.header.seq`` (dropped messages: the
same rows missing from every file) is a warning naming the trial, the rows and the lines; the
rows are kept as they are (blocks then span the gap), since splitting a trial would change
every block after it.
"""

from __future__ import annotations

import csv
import hashlib
import io
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
import pandas as pd

from kinodyn.data.descriptions import object_name, read_descriptions
from kinodyn.data.labels import check_trial_length
from kinodyn.data.plausibility import check_plausible, warn_seq_gaps
from kinodyn.data.rawformat import (
    DESCRIPTION_COLUMNS,
    GET_DATA_HINT,
    SEQ_COLUMN,
    SPLIT_FOLDERS,
    STAMP_COLUMN,
    TIME_COLUMN,
    backwards_reason,
    cell_reason,
    is_integer_text,
)
from kinodyn.errors import RawDataError
from kinodyn.names.features import FeatureLayout

logger = logging.getLogger(__name__)

@dataclass(frozen=True)
class Topic:
    """One parsed topic file: ``values`` is ``(R, n_columns)`` float64, the rest ``(R,)`` int64."""

    seq: np.ndarray
    time_ns: np.ndarray
    stamp_ns: np.ndarray
    values: np.ndarray
    line_numbers: np.ndarray  # 1-based file line of each row


@dataclass(frozen=True)
class Trial:
    """One trial's aligned rows: ``features`` is ``(R, L)`` float64 in the layout's row order."""

    trial_id: str
    seq: np.ndarray
    stamp_ns: np.ndarray
    features: np.ndarray
    digest: str
    #: 1-based file line of each row, per topic file
    line_numbers: dict[str, np.ndarray] = field(default_factory=dict)


def _header_names(header: str, header_line: int, trial: str, name: str,
                  value_columns: Sequence[str]) -> list[str]:
    """The header's column names, checked: the time column first, no name twice, every
    needed column there."""
    if not header.startswith(TIME_COLUMN):
        raise RawDataError(
            trial, name, f"header line absent: expected a first line starting with "
            f"'{TIME_COLUMN}', found {header[:60]!r}", line=header_line)
    names = header.split(",")
    duplicated = sorted({column for column in names if names.count(column) > 1})
    if duplicated:
        raise RawDataError(trial, name, "column name appears more than once in the header",
                           line=header_line, column=duplicated[0])
    for column in [TIME_COLUMN, SEQ_COLUMN, STAMP_COLUMN, *value_columns]:
        if column not in names:
            raise RawDataError(
                trial, name, f"column is missing from the header (it has {', '.join(names)})",
                line=header_line, column=column)
    return names


# One pass over the file, on purpose: each check names the line and column it failed on.
def read_topic(path: Path, trial: str, value_columns: Sequence[str]) -> Topic:
    """Parse one ``rostopic echo -p`` CSV file.

    Blank lines and CRLF line ends are tolerated; extra columns are ignored.
    """
    name = path.name
    if not path.is_file():
        raise RawDataError(trial, name, "file is missing")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        line = path.read_bytes()[: error.start].count(b"\n") + 1
        raise RawDataError(trial, name, "is not UTF-8 text", line=line) from None
    lines = text.splitlines()
    numbered = [(number, line) for number, line in enumerate(lines, start=1) if line.strip()]
    if not numbered:
        raise RawDataError(trial, name, "file is empty")
    header_line, header = numbered[0]
    names = _header_names(header, header_line, trial, name, value_columns)
    needed = [TIME_COLUMN, SEQ_COLUMN, STAMP_COLUMN, *value_columns]
    body = numbered[1:]
    if not body:
        raise RawDataError(trial, name, "file has a header but no data rows", line=header_line)
    n_fields = len(names)
    for number, line in body:
        if line.count(",") + 1 != n_fields:
            raise RawDataError(
                trial, name, f"row has {line.count(',') + 1} fields, the header {n_fields}",
                line=number)
    line_numbers = np.fromiter((number for number, _ in body), dtype=np.int64, count=len(body))
    body_text = "\n".join(line for _, line in body)
    integer_columns = (SEQ_COLUMN, TIME_COLUMN, STAMP_COLUMN)
    # No quoting: the exports never quote, and a stray '"' must not merge rows.
    values: np.ndarray | None
    try:  # fast path: the C parser converts the value cells; any failure is located below
        table = pd.read_csv(
            io.StringIO(body_text), header=None, names=names, usecols=needed, engine="c",
            dtype={c: (str if c in integer_columns else np.float64) for c in needed},
            na_filter=False, quoting=csv.QUOTE_NONE)
        values = table[list(value_columns)].to_numpy(dtype=np.float64)
        if not np.isfinite(values).all():
            raise ValueError("non-finite value")
    except (ValueError, OverflowError):
        table = pd.read_csv(io.StringIO(body_text), header=None, names=names, usecols=needed,
                            dtype=str, keep_default_na=False, engine="c",
                            quoting=csv.QUOTE_NONE)
        values = None
    # Integer cells are always checked as text: the C parser would take '1.5e3' or '802.0'.
    columns = {c: _parse_column(table, c, True, trial, name, line_numbers)
               for c in integer_columns}
    if values is None:
        values = np.column_stack([_parse_column(table, c, False, trial, name, line_numbers)
                                  for c in value_columns])
    seq, time_ns, stamp_ns = (columns[c] for c in integer_columns)
    for column, stamps in ((TIME_COLUMN, time_ns), (STAMP_COLUMN, stamp_ns)):
        backwards = np.flatnonzero(np.diff(stamps) < 0)
        if backwards.size:
            row = int(backwards[0]) + 1
            raise RawDataError(trial, name, backwards_reason(stamps[row], stamps[row - 1]),
                               line=int(line_numbers[row]), column=column)
    return Topic(seq, time_ns, stamp_ns, values, line_numbers)


def _parse_column(
    table: pd.DataFrame, column: str, integer: bool, trial: str, name: str,
    line_numbers: np.ndarray,
) -> np.ndarray:
    """Convert one column of text cells, raising on the first cell that is not a valid number."""
    if integer:  # vectorised check; the cell-by-cell one below only locates a failure
        text = table[column]
        if text.str.match(r"\s*[+-]?[0-9]+\s*$").to_numpy(dtype=bool).all():
            try:
                return text.astype(np.int64).to_numpy()
            except OverflowError:
                pass
    cells = table[column].to_numpy()
    parsed = pd.to_numeric(pd.Series(cells), errors="coerce").to_numpy(dtype=float)
    ok = np.isfinite(parsed)
    if integer:
        ok &= np.array([is_integer_text(cell) for cell in cells], dtype=bool)
    if ok.all():
        return pd.Series(cells).astype(np.int64).to_numpy() if integer else parsed
    first = int(np.flatnonzero(~ok)[0])
    raise RawDataError(trial, name, cell_reason(cells[first], integer),
                       line=int(line_numbers[first]), column=column)


# The readers of the authors' raw format default to the paper's layout, the one that format was
# written with; the pipeline always passes its layout (stage ingest, the notebook loader).
def read_trial(folder: Path, trial_id: str, layout: FeatureLayout) -> Trial:
    """Read and align the topic files of one trial folder that ``layout``'s features name."""
    topics = [(file, read_topic(folder / file, trial_id, columns))
              for file, columns in layout.sources]
    reference_file, reference = topics[0]
    for file, topic in topics[1:]:
        if len(topic.seq) != len(reference.seq):
            longer_file, longer, shorter = (
                (file, topic, reference) if len(topic.seq) > len(reference.seq)
                else (reference_file, reference, topic))
            raise RawDataError(
                trial_id, longer_file,
                f"unequal row counts: {reference_file} has {len(reference.seq)} rows, "
                f"{file} has {len(topic.seq)}; this is the first row without a partner",
                line=int(longer.line_numbers[len(shorter.seq)]))
        mismatch = np.flatnonzero(topic.seq != reference.seq)
        if mismatch.size:
            row = int(mismatch[0])
            raise RawDataError(
                trial_id, file,
                f"field.header.seq {topic.seq[row]} does not match {reference_file}'s "
                f"{reference.seq[row]} on the same row",
                line=int(topic.line_numbers[row]), column=SEQ_COLUMN)
    features = np.concatenate([topic.values for _, topic in topics], axis=1)
    features = features[:, list(layout.source_rows)]
    warn_seq_gaps(trial_id, reference_file, reference.seq, reference.line_numbers)
    return Trial(trial_id, reference.seq, reference.stamp_ns, features,
                 trial_digest(folder, layout),
                 {file: topic.line_numbers for file, topic in topics})


def trial_digest(folder: Path, layout: FeatureLayout) -> str:
    """SHA-256 over the bytes of the files the features come from (a missing file hashes empty)."""
    digest = hashlib.sha256()
    for file, _ in layout.sources:
        path = folder / file
        digest.update(path.read_bytes() if path.is_file() else b"")
    return digest.hexdigest()


class TrialSource(Protocol):
    """Trials read from something other than CSV trial folders (``dataset.source``; the bags
    of :class:`kinodyn.data.bagsource.BagSource`): the same :class:`Trial` rows, found, read,
    hashed and value-checked by the source, which names its own places in errors."""

    def discover(self, raw_dir: Path) -> dict[str, list[str]]: ...

    def read(self, folder: str, trial_id: str) -> Trial: ...

    def digest(self, folder: str, trial_id: str) -> str: ...

    def check_plausible(self, rows: pd.DataFrame,
                        line_numbers: dict[str, dict[str, np.ndarray]]) -> None: ...


@dataclass(frozen=True)
class IngestResult:
    """The raw data as tables.

    ``rows``: one row per timestep, columns trial, row, seq, stamp_ns and the features' names.
    ``trials``: one row per distinct trial with its metadata, row count and folders.
    ``splits``: split name -> {"train": [trial ids], "test": [trial ids]}.
    """

    rows: pd.DataFrame
    trials: pd.DataFrame
    splits: dict[str, dict[str, list[str]]]


def discover_trials(raw_dir: Path) -> dict[str, list[str]]:
    """Map each trial id ``<day>/<trial>`` to the split folders that hold it."""
    if not raw_dir.is_dir():
        raise RawDataError(None, str(raw_dir),
                           f"raw data directory does not exist; {GET_DATA_HINT}")
    found: dict[str, list[str]] = {}
    for split_folder in SPLIT_FOLDERS:
        base = raw_dir / split_folder
        if not base.is_dir():
            continue
        for day in sorted(p for p in base.iterdir() if p.is_dir()):
            for trial in sorted(p for p in day.iterdir() if p.is_dir()):
                found.setdefault(f"{day.name}/{trial.name}", []).append(split_folder)
    if not found:
        raise RawDataError(
            None, str(raw_dir),
            f"no trials found (expected {'/, '.join(SPLIT_FOLDERS)}/ holding <day>/<trial>/); "
            f"{GET_DATA_HINT}")
    return dict(sorted(found.items()))


def ingest(
    raw_dir: Path,
    descriptions_path: Path,
    objects: Sequence[str],
    unknown_object_fold: str | None,
    block_size: int | None = None,
    max_horizon: int | None = None,
    generalization_split: str | None = "zucchini_out",
    *,
    layout: FeatureLayout,
    source: TrialSource | None = None,
) -> IngestResult:
    """Read every trial once, check it, and build the rows, trials and splits tables.

    ``layout`` says which files and columns hold the features (``dataset.features``);
    ``source``, where given, finds and reads the trials instead (``dataset.source: bag``).

    A trial found in several split folders must have byte-identical files there. With
    ``block_size`` and ``max_horizon`` given, each trial needs at least ``max_horizon + 2``
    blocks of ``block_size`` rows (one labelled sample); the pipeline checks that in its label
    stage instead, where the horizon is used. Trials with no description are kept with an
    unknown object; in the leave-one-object-out folds they sit on the training side of the
    ``unknown_object_fold`` fold and are left out of the others (as the authors' generalisation
    split had ``12_05/25``). With no ``objects`` (and a descriptions file of just its header)
    the splits are the folder splits only. Object names are compared and kept in NFC form
    (:func:`kinodyn.data.descriptions.object_name`).
    """
    objects = [object_name(o) for o in objects]
    unknown_object_fold = None if unknown_object_fold is None else object_name(
        unknown_object_fold)
    membership = discover_trials(raw_dir) if source is None else source.discover(raw_dir)
    descriptions = read_descriptions(descriptions_path, objects).set_index("trial")
    row_frames: list[pd.DataFrame] = []
    trial_records: list[dict[str, object]] = []
    line_numbers: dict[str, dict[str, np.ndarray]] = {}
    for trial_id, folders in membership.items():
        trial = (read_trial(raw_dir / folders[0] / trial_id, trial_id, layout)
                 if source is None else source.read(folders[0], trial_id))
        for other in folders[1:]:
            if (trial_digest(raw_dir / other / trial_id, layout) if source is None
                    else source.digest(other, trial_id)) != trial.digest:
                raise RawDataError(
                    trial_id, f"{other}/{trial_id}",
                    f"duplicate trial id with different content from {folders[0]}/{trial_id}")
        n_rows = len(trial.seq)
        line_numbers[trial_id] = trial.line_numbers
        if block_size is not None and max_horizon is not None:
            check_trial_length(trial_id, n_rows, block_size, max_horizon, layout)
        frame = pd.DataFrame(trial.features, columns=list(layout.names))
        frame.insert(0, "stamp_ns", trial.stamp_ns)
        frame.insert(0, "seq", trial.seq)
        frame.insert(0, "row", np.arange(n_rows, dtype=np.int32))
        frame.insert(0, "trial", trial_id)
        row_frames.append(frame)
        described = trial_id in descriptions.index
        record: dict[str, object] = {"trial": trial_id, "day": trial_id.split("/")[0]}
        for key in list(DESCRIPTION_COLUMNS.values())[1:]:
            record[key] = descriptions.at[trial_id, key] if described else None
        record.update(n_rows=n_rows, folders=",".join(folders), sha256=trial.digest)
        trial_records.append(record)
    unknown = sorted(set(descriptions.index) - set(membership))
    if unknown:
        raise RawDataError(unknown[0], descriptions_path.name,
                           "trial is described but has no folder under the raw directory")
    trials = pd.DataFrame.from_records(trial_records)
    trials["repetitions"] = trials["repetitions"].astype("Int64")
    for column in ("Ka", "duration_s", "sawing_range_m", "z_step_m"):
        trials[column] = trials[column].astype("Float64")
    trials["object"] = trials["object"].astype("string")
    rows = pd.concat(row_frames, ignore_index=True)
    if source is None:
        check_plausible(rows, layout, line_numbers)
    else:
        source.check_plausible(rows, line_numbers)
    splits = build_splits(trials, objects, unknown_object_fold, generalization_split)
    logger.info("ingested %d trials, %d rows, %d splits", len(trials), len(rows), len(splits))
    return IngestResult(rows=rows, trials=trials, splits=splits)


def build_splits(
    trials: pd.DataFrame, objects: Sequence[str], unknown_object_fold: str | None,
    generalization_split: str | None = "zucchini_out",
) -> dict[str, dict[str, list[str]]]:
    """The paper's two folder splits and one leave-one-object-out fold per object.

    ``random`` and ``generalization_split`` (the cutting data's ``zucchini_out``) come from
    folder membership (train/test and generalization_train/generalization_test);
    ``loo_<object>`` from the descriptions. ``generalization_split`` None: a dataset with no
    generalization folders; no ``objects``: no leave-one-object-out folds.
    """
    def in_folder(folder: str) -> list[str]:
        return [t for t, f in zip(trials["trial"], trials["folders"], strict=True)
                if folder in f.split(",")]

    splits: dict[str, dict[str, list[str]]] = {
        "random": {"train": in_folder("train"), "test": in_folder("test")}}
    if generalization_split is not None:
        splits[generalization_split] = {"train": in_folder("generalization_train"),
                                        "test": in_folder("generalization_test")}
    known = trials["object"].notna()
    for held_out in objects:
        test = trials.loc[known & (trials["object"] == held_out), "trial"].tolist()
        train_mask = known & (trials["object"] != held_out)
        if held_out == unknown_object_fold:
            train_mask |= ~known
        splits[f"loo_{held_out}"] = {"train": trials.loc[train_mask, "trial"].tolist(),
                                     "test": test}
    for name, sides in splits.items():
        for side, members in sides.items():
            if not members:
                raise RawDataError(None, None, f"split {name!r} has no {side} trials; check the "
                                   "split folders and the objects in the descriptions file")
    return splits
