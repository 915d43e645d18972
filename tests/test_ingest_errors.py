"""Every way the raw data can be wrong stops ingest with a located RawDataError.

Each failure test asserts the exact trial, file, 1-based line and column of the error and that
the message starts with them; each tolerated case asserts the parsed values exactly. The
synthetic files come from ``rawfactory``: data row i of a fresh file is on line i + 2, and its
values are the hand-checkable ``default_*`` arrays.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rawfactory import (
    DT_NS,
    FILE_OFFSET_NS,
    FILES,
    OBJECTS,
    STAMP_LAG_NS,
    T0_NS,
    default_f_ref,
    default_forces,
    default_positions,
    descriptions_path,
    insert_line,
    minimal_trials,
    read_lines,
    replace_line,
    set_cell,
    topic_text,
    write_dataset,
    write_trial,
)

from kinodyn.data.ingest import ingest, read_descriptions, read_topic, read_trial
from kinodyn.errors import RawDataError
from kinodyn.names.features import PAPER_FEATURES

TRIAL = "06_05/02"
N_ROWS = 5  # data on lines 2..6
COLUMNS = dict(PAPER_FEATURES.sources)  # file -> its three value columns
INGEST_OPTIONS = {"objects": OBJECTS, "unknown_object_fold": "zucchini", "block_size": 2,
                  "max_horizon": 1, "layout": PAPER_FEATURES}  # (H + 2) * M = 6 rows needed


def assert_located(
    error: RawDataError, trial: str | None, file: str | None, line: int | None,
    column: str | None,
) -> None:
    """The error's fields are exactly these, and its message starts by naming them."""
    assert (error.trial, error.file, error.line, error.column) == (trial, file, line, column)
    where = []
    if trial is not None:
        where.append(f"trial {trial}")
    if file is not None:
        where.append(file)
    if line is not None:
        where.append(f"line {line}")
    if column is not None:
        where.append(f"column '{column}'")
    message = str(error)
    assert message.startswith(", ".join(where) + ": ") if where else message == error.reason


def expected_features(n_rows: int) -> np.ndarray:
    return np.hstack([default_positions(n_rows), default_forces(n_rows), default_f_ref(n_rows)])


@pytest.fixture
def trial_dir(tmp_path: Path) -> Path:
    """A valid trial of N_ROWS rows with the default values."""
    return write_trial(tmp_path / TRIAL, N_ROWS)


def read_error(folder: Path) -> RawDataError:
    with pytest.raises(RawDataError) as caught:
        read_trial(folder, TRIAL, PAPER_FEATURES)
    return caught.value


def dataset(tmp_path: Path, trials: dict | None = None, descriptions: dict | None = None) -> Path:
    return write_dataset(tmp_path, minimal_trials() if trials is None else trials, descriptions)


def ingest_error(tmp_path: Path, raw_dir: Path, **options: object) -> RawDataError:
    with pytest.raises(RawDataError) as caught:
        ingest(raw_dir, descriptions_path(tmp_path), **{**INGEST_OPTIONS, **options})
    return caught.value


def drop_column(path: Path, column: str) -> None:
    lines = read_lines(path)
    index = lines[0].split(",").index(column)
    for number, line in enumerate(lines, start=1):
        cells = line.split(",")
        del cells[index]
        replace_line(path, number, ",".join(cells))


# --- the valid baselines the failures below start from ---------------------------------------


def test_valid_trial_reads_the_written_values(trial_dir: Path) -> None:
    trial = read_trial(trial_dir, TRIAL, PAPER_FEATURES)
    assert trial.trial_id == TRIAL
    np.testing.assert_array_equal(trial.seq, [799, 800, 801, 802, 803])
    np.testing.assert_array_equal(
        trial.stamp_ns, [T0_NS + i * DT_NS - STAMP_LAG_NS for i in range(5)])
    assert trial.stamp_ns[0] == 1_588_764_047_999_950_000
    # row 1 by hand: p = (0.5, 0.01, 0.199), F = (0, 1.5, -2.25), u = (0, -1.5, 1.1)
    np.testing.assert_array_equal(
        trial.features[1], [0.5, 0.01, 0.199, 0.0, 1.5, -2.25, 0.0, -1.5, 1.1])
    np.testing.assert_array_equal(trial.features, expected_features(5))


def test_valid_dataset_ingests(tmp_path: Path) -> None:
    result = ingest(dataset(tmp_path), descriptions_path(tmp_path), **INGEST_OPTIONS)
    assert result.splits == {
        "random": {"train": ["06_05/01", "06_05/02"], "test": ["12_05/01"]},
        "zucchini_out": {"train": ["06_05/02", "12_05/01"], "test": ["06_05/01"]},
        "loo_zucchini": {"train": ["06_05/02", "12_05/01"], "test": ["06_05/01"]},
        "loo_potato": {"train": ["06_05/01", "12_05/01"], "test": ["06_05/02"]},
        "loo_carrot": {"train": ["06_05/01", "06_05/02"], "test": ["12_05/01"]},
    }
    assert result.trials["trial"].tolist() == ["06_05/01", "06_05/02", "12_05/01"]
    assert result.trials["n_rows"].tolist() == [6, 6, 6]  # exactly (H + 2) * M: kept
    assert result.trials["folders"].tolist() == [
        "train,generalization_test", "train,generalization_train", "test,generalization_train"]
    assert result.trials["Ka"].tolist() == [0.001, 0.001, 0.001]
    assert len(result.rows) == 18
    np.testing.assert_array_equal(
        result.rows.loc[result.rows["trial"] == "06_05/02", "p_x":"u_z"].to_numpy(),
        expected_features(6))


# --- failures in one trial's files ----------------------------------------------------------


@pytest.mark.parametrize("missing", FILES)
def test_missing_topic_file(tmp_path: Path, missing: str) -> None:
    folder = write_trial(tmp_path / TRIAL, N_ROWS, files=[f for f in FILES if f != missing])
    error = read_error(folder)
    assert_located(error, TRIAL, missing, None, None)
    assert error.reason == "file is missing"


@pytest.mark.parametrize(
    ("file", "column", "how"),
    [
        ("positions.txt", "field.vector.y", "renamed"),
        ("forces.txt", "field.wrench.force.z", "removed"),
        ("f_ref.txt", "field.header.seq", "renamed"),
        ("f_ref.txt", "field.header.stamp", "removed"),
    ],
)
def test_missing_or_renamed_column(trial_dir: Path, file: str, column: str, how: str) -> None:
    path = trial_dir / file
    if how == "renamed":
        replace_line(path, 1, read_lines(path)[0].replace(column, column.upper()))
    else:
        drop_column(path, column)
    error = read_error(trial_dir)
    assert_located(error, TRIAL, file, 1, column)
    assert error.reason.startswith("column is missing from the header")


@pytest.mark.parametrize(("leading_blank", "line"), [(False, 1), (True, 2)])
def test_header_line_absent(trial_dir: Path, leading_blank: bool, line: int) -> None:
    path = trial_dir / "forces.txt"
    replace_line(path, 1, None)  # the first data row is now the first line
    if leading_blank:
        insert_line(path, 1, "")
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "forces.txt", line, None)
    assert error.reason.startswith("header line absent")


def test_duplicated_header_column(trial_dir: Path) -> None:
    path = trial_dir / "positions.txt"
    replace_line(path, 1, read_lines(path)[0].replace("field.header.frame_id", "field.vector.x"))
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "positions.txt", 1, "field.vector.x")


@pytest.mark.parametrize(
    ("file", "line", "column", "text"),
    [
        ("positions.txt", 4, "field.vector.y", "abc"),
        ("forces.txt", 6, "field.wrench.force.x", "1;5"),
        ("f_ref.txt", 3, "field.vector.z", ""),
        ("forces.txt", 4, "field.wrench.force.y", '"2.0"'),
        ("f_ref.txt", 2, "field.header.seq", "8o0"),
        # integer cells the C parser alone would have taken: 1.6e18 as a time, 802.0 as 802
        ("forces.txt", 3, "%time", "1.6e18"),
        ("positions.txt", 2, "field.header.stamp", "True"),
        ("positions.txt", 5, "field.header.seq", "802.0"),
        ("positions.txt", 3, "%time", "99999999999999999999"),  # beyond int64
    ],
)
def test_non_numeric_cell(
    trial_dir: Path, file: str, line: int, column: str, text: str
) -> None:
    set_cell(trial_dir / file, line, column, text)
    error = read_error(trial_dir)
    assert_located(error, TRIAL, file, line, column)
    assert error.reason.startswith(f"non-numeric cell {text!r}")


@pytest.mark.parametrize("text", ["nan", "NaN", "inf", "-inf", "Infinity", "1e400"])
@pytest.mark.parametrize(
    ("file", "line", "column"),
    [("f_ref.txt", 3, "field.vector.z"), ("positions.txt", 6, "field.vector.x")],
)
def test_nan_or_inf_in_a_used_column(
    trial_dir: Path, file: str, line: int, column: str, text: str
) -> None:
    set_cell(trial_dir / file, line, column, text)
    error = read_error(trial_dir)
    assert_located(error, TRIAL, file, line, column)
    assert error.reason.startswith(f"NaN or infinite value {text!r}")


def test_row_with_a_missing_field(trial_dir: Path) -> None:
    path = trial_dir / "f_ref.txt"
    replace_line(path, 5, read_lines(path)[4].rsplit(",", 1)[0])
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "f_ref.txt", 5, None)
    assert error.reason == "row has 6 fields, the header 7"


@pytest.mark.parametrize(
    ("odd_file", "odd_rows", "blamed_file", "line"),
    [
        ("forces.txt", 6, "forces.txt", 7),  # forces' row 5 (line 7) has no partner
        ("f_ref.txt", 4, "positions.txt", 6),  # positions' row 4 (line 6) has none
    ],
)
def test_unequal_row_counts(
    tmp_path: Path, odd_file: str, odd_rows: int, blamed_file: str, line: int
) -> None:
    folder = write_trial(tmp_path / TRIAL, N_ROWS, files=[f for f in FILES if f != odd_file])
    write_trial(folder, odd_rows, files=[odd_file])
    error = read_error(folder)
    assert_located(error, TRIAL, blamed_file, line, None)
    assert error.reason.startswith("unequal row counts")


def test_seq_misaligned_on_one_row(trial_dir: Path) -> None:
    set_cell(trial_dir / "f_ref.txt", 4, "field.header.seq", "900")  # was 801
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "f_ref.txt", 4, "field.header.seq")
    assert error.reason == "field.header.seq 900 does not match positions.txt's 801 on the same row"


def test_seq_shifted_by_one(tmp_path: Path) -> None:
    folder = write_trial(tmp_path / TRIAL, N_ROWS, files=["positions.txt", "f_ref.txt"])
    write_trial(folder, N_ROWS, files=["forces.txt"], seq_start=800)
    error = read_error(folder)
    assert_located(error, TRIAL, "forces.txt", 2, "field.header.seq")


@pytest.mark.parametrize("back_ns", [DT_NS, 1])
@pytest.mark.parametrize(
    ("file", "column"), [("positions.txt", "%time"), ("forces.txt", "field.header.stamp")]
)
def test_timestamps_going_backwards(trial_dir: Path, file: str, column: str, back_ns: int) -> None:
    row_2 = T0_NS + 2 * DT_NS + FILE_OFFSET_NS[file]  # row 2's %time, on line 4
    if column == "field.header.stamp":
        row_2 -= STAMP_LAG_NS
    set_cell(trial_dir / file, 5, column, str(row_2 - back_ns))  # row 3 now before row 2
    error = read_error(trial_dir)
    assert_located(error, TRIAL, file, 5, column)
    assert error.reason == f"timestamp goes backwards ({row_2 - back_ns} after {row_2})"


def test_equal_timestamps_are_not_backwards(trial_dir: Path) -> None:
    set_cell(trial_dir / "positions.txt", 5, "%time", str(T0_NS + 2 * DT_NS))  # = row 2's
    topic = read_topic(trial_dir / "positions.txt", TRIAL, COLUMNS["positions.txt"])
    np.testing.assert_array_equal(
        topic.time_ns, [T0_NS, T0_NS + DT_NS, T0_NS + 2 * DT_NS, T0_NS + 2 * DT_NS,
                        T0_NS + 4 * DT_NS])


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        ("", None, "file is empty"),
        ("\n \n\t\n", None, "file is empty"),
        (None, 1, "file has a header but no data rows"),
    ],
)
def test_empty_file(trial_dir: Path, text: str | None, line: int | None, reason: str) -> None:
    path = trial_dir / "forces.txt"
    content = read_lines(path)[0] + "\n\n" if text is None else text
    path.write_bytes(content.encode())
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "forces.txt", line, None)
    assert error.reason == reason


def test_not_utf8(trial_dir: Path) -> None:
    path = trial_dir / "positions.txt"
    data = path.read_bytes().split(b"\n")
    data[3] = data[3].replace(b"0.02", b"0.\xff2")
    path.write_bytes(b"\n".join(data))
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "positions.txt", 4, None)


# --- failures across the dataset ------------------------------------------------------------


def test_trial_shorter_than_h_plus_2_blocks(tmp_path: Path) -> None:
    trials = minimal_trials()
    trials["06_05/02"]["n_rows"] = 5
    error = ingest_error(tmp_path, dataset(tmp_path, trials))
    assert_located(error, "06_05/02", "positions.txt", 6, None)
    assert error.reason == ("trial has 5 rows, fewer than the 6 needed for one sample "
                            "(H + 2 = 3 blocks of M = 2)")


def test_trial_shorter_than_h_plus_2_blocks_larger_h(tmp_path: Path) -> None:
    # 6 rows are enough for M = 2, H = 1 (see test_valid_dataset_ingests), not for M = 1, H = 5
    error = ingest_error(tmp_path, dataset(tmp_path), block_size=1, max_horizon=5)
    assert_located(error, "06_05/01", "positions.txt", 7, None)
    assert "fewer than the 7 needed" in error.reason


@pytest.mark.parametrize("edit", ["cell", "crlf"])
def test_duplicate_trial_id_with_different_content(tmp_path: Path, edit: str) -> None:
    raw_dir = dataset(tmp_path)  # 06_05/02 is in train/ and generalization_train/
    copy = raw_dir / "generalization_train" / "06_05/02" / "forces.txt"
    if edit == "cell":
        set_cell(copy, 3, "field.wrench.force.y", "7.0")
    else:
        copy.write_bytes(copy.read_bytes().replace(b"\n", b"\r\n"))
    assert copy.read_bytes() != (raw_dir / "train" / "06_05/02" / "forces.txt").read_bytes()
    error = ingest_error(tmp_path, raw_dir)
    assert_located(error, "06_05/02", "generalization_train/06_05/02", None, None)
    assert error.reason == "duplicate trial id with different content from train/06_05/02"


@pytest.mark.parametrize("obj", ["cucumber", "Zucchini", ""])
def test_descriptions_unknown_object(tmp_path: Path, obj: str) -> None:
    raw_dir = dataset(tmp_path, descriptions={
        "06_05/01": "zucchini", "06_05/02": obj, "12_05/01": "carrot"})
    error = ingest_error(tmp_path, raw_dir)
    assert_located(error, "06_05/02", "dataset_descriptions.csv", 3, "Object")
    assert error.reason == f"unknown object {obj!r} (known: zucchini, potato, carrot)"


@pytest.mark.parametrize(
    ("column", "index", "text"),
    [("Ka", 1, "0,0,1"), ("Duration (s)", 2, "two"), ("Repetitions", 4, ""),
     ("Z decrements (m)", 5, "nan"), ("Ka", 1, "1_0"), ("Repetitions", 4, "1,5")],
)
def test_descriptions_malformed_number(tmp_path: Path, column: str, index: int, text: str) -> None:
    dataset(tmp_path)
    path = descriptions_path(tmp_path)
    cells = read_lines(path)[3].split(";")  # line 4: 12_05/01
    cells[index] = text
    replace_line(path, 4, ";".join(cells))
    assert path.read_bytes().count(b"\r\n") == 4  # still CRLF throughout
    with pytest.raises(RawDataError) as caught:
        read_descriptions(path, OBJECTS)
    assert_located(caught.value, "12_05/01", "dataset_descriptions.csv", 4, column)
    expected = "an integer" if column == "Repetitions" else "a number"
    assert caught.value.reason == f"malformed number {text!r} (expected {expected})"


def test_descriptions_column_given_twice_is_refused(tmp_path: Path) -> None:
    # a second Object column used to win silently: 06_05/01 would be tested as a potato
    dataset(tmp_path)
    path = descriptions_path(tmp_path)
    lines = read_lines(path)
    replace_line(path, 1, lines[0] + ";Object")
    for line, obj in ((2, "potato"), (3, "potato"), (4, "carrot")):
        replace_line(path, line, f"{lines[line - 1]};{obj}")
    with pytest.raises(RawDataError) as caught:
        read_descriptions(path, OBJECTS)
    assert_located(caught.value, None, "dataset_descriptions.csv", 1, "Object")
    assert caught.value.reason == "column name appears more than once in the header"


CELERI_NFC = "c\u00e9leri"  # é as one code point
CELERI_NFD = "ce\u0301leri"  # e and a combining acute accent: looks the same


@pytest.mark.parametrize(("listed", "described"), [(CELERI_NFC, CELERI_NFD),
                                                   (CELERI_NFD, CELERI_NFC)])
def test_object_names_are_compared_in_nfc_form(tmp_path: Path, listed: str,
                                               described: str) -> None:
    raw_dir = dataset(tmp_path, descriptions={
        "06_05/01": "zucchini", "06_05/02": "potato", "12_05/01": described})
    result = ingest(raw_dir, descriptions_path(tmp_path), objects=("zucchini", "potato", listed),
                    unknown_object_fold="zucchini", layout=PAPER_FEATURES)
    assert result.trials["object"].tolist() == ["zucchini", "potato", CELERI_NFC]
    assert result.splits[f"loo_{CELERI_NFC}"] == {"train": ["06_05/01", "06_05/02"],
                                                 "test": ["12_05/01"]}


def test_descriptions_parse_decimal_commas(tmp_path: Path) -> None:
    dataset(tmp_path)
    frame = read_descriptions(descriptions_path(tmp_path), OBJECTS)
    assert frame.to_dict("records")[2] == {
        "trial": "12_05/01", "Ka": 0.001, "duration_s": 2.0, "sawing_range_m": 0.03,
        "repetitions": 1, "z_step_m": 0.02, "object": "carrot"}


def test_raw_directory_absent(tmp_path: Path) -> None:
    raw_dir = tmp_path / "cutting_datasets"
    error = ingest_error(tmp_path, raw_dir)
    assert_located(error, None, str(raw_dir), None, None)
    assert "dvc get" in str(error)
    assert error.reason.startswith("raw data directory does not exist")


@pytest.mark.parametrize("layout", ["nothing", "empty day folders"])
def test_raw_directory_empty(tmp_path: Path, layout: str) -> None:
    raw_dir = tmp_path / "cutting_datasets"
    raw_dir.mkdir()
    if layout == "empty day folders":
        (raw_dir / "train" / "06_05").mkdir(parents=True)
        (raw_dir / "test").mkdir()
    error = ingest_error(tmp_path, raw_dir)
    assert_located(error, None, str(raw_dir), None, None)
    assert "dvc get" in str(error)
    assert error.reason.startswith("no trials found")


@pytest.mark.parametrize(
    ("trial", "change", "split", "side"),
    [
        ("12_05/01", {"folders": ("generalization_train",)}, "random", "test"),
        ("06_05/01", {"folders": ("train",)}, "zucchini_out", "test"),
        ("12_05/01", {"object": "potato"}, "loo_carrot", "test"),
    ],
)
def test_split_with_no_trials(
    tmp_path: Path, trial: str, change: dict, split: str, side: str
) -> None:
    trials = minimal_trials()
    trials[trial].update(change)
    error = ingest_error(tmp_path, dataset(tmp_path, trials))
    assert_located(error, None, None, None, None)
    assert str(error).startswith(f"split {split!r} has no {side} trials; ")


def test_split_with_no_train_trials(tmp_path: Path) -> None:
    trials = minimal_trials()
    trials["06_05/01"]["folders"] = ("test", "generalization_test")
    trials["06_05/02"]["folders"] = ("test", "generalization_train")
    error = ingest_error(tmp_path, dataset(tmp_path, trials))
    assert_located(error, None, None, None, None)
    assert str(error).startswith("split 'random' has no train trials; ")


def test_error_propagates_before_anything_is_returned(tmp_path: Path) -> None:
    raw_dir = dataset(tmp_path)
    # the last trial ingest reads (12_05/01, first found in test/), on its last row
    set_cell(raw_dir / "test" / "12_05/01" / "f_ref.txt", 7, "field.vector.x", "x")
    before = {p: p.read_bytes() for p in sorted(tmp_path.rglob("*")) if p.is_file()}
    result = "not assigned"
    with pytest.raises(RawDataError) as caught:
        result = ingest(raw_dir, descriptions_path(tmp_path), **INGEST_OPTIONS)
    assert result == "not assigned"
    assert_located(caught.value, "12_05/01", "f_ref.txt", 7, "field.vector.x")
    after = {p: p.read_bytes() for p in sorted(tmp_path.rglob("*")) if p.is_file()}
    assert after == before  # nothing created, removed or changed
    assert len(before) == 6 * 3 + 1  # 3 trials in 2 folders each, and the descriptions


# --- tolerated deviations -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("blank_at", "trailing", "lines"),
    [
        ([4], False, [2, 3, 5, 6, 7]),
        ([], True, [2, 3, 4, 5, 6]),  # like the real 12_05/03 and 12_05/24
        ([3, 4, 7], True, [2, 5, 6, 8, 9]),
    ],
)
def test_blank_lines_are_skipped(
    tmp_path: Path, blank_at: list[int], trailing: bool, lines: list[int]
) -> None:
    folder = write_trial(tmp_path / TRIAL, N_ROWS, trailing_blank_line=trailing,
                         files=["positions.txt"])
    write_trial(folder, N_ROWS, files=["forces.txt", "f_ref.txt"])
    path = folder / "positions.txt"
    for line in blank_at:
        insert_line(path, line, "")
    topic = read_topic(path, TRIAL, COLUMNS["positions.txt"])
    np.testing.assert_array_equal(topic.line_numbers, lines)
    np.testing.assert_array_equal(topic.seq, [799, 800, 801, 802, 803])
    np.testing.assert_array_equal(topic.values, default_positions(5))
    np.testing.assert_array_equal(read_trial(folder, TRIAL, PAPER_FEATURES).features,
                                  expected_features(5))


def test_line_numbers_count_blank_lines(trial_dir: Path) -> None:
    path = trial_dir / "forces.txt"
    insert_line(path, 3, "")  # data row 1 moves to line 4, row 2 to line 5
    set_cell(path, 5, "field.wrench.force.z", "?")
    error = read_error(trial_dir)
    assert_located(error, TRIAL, "forces.txt", 5, "field.wrench.force.z")


def test_crlf_line_ends(tmp_path: Path) -> None:
    folder = write_trial(tmp_path / TRIAL, N_ROWS, line_end="\r\n", trailing_blank_line=True)
    assert (folder / "f_ref.txt").read_bytes().endswith(b",1.4\r\n\r\n")
    trial = read_trial(folder, TRIAL, PAPER_FEATURES)
    np.testing.assert_array_equal(trial.features, expected_features(5))
    np.testing.assert_array_equal(trial.seq, [799, 800, 801, 802, 803])
    set_cell(folder / "positions.txt", 4, "field.vector.z", "0.1.9")
    assert_located(read_error(folder), TRIAL, "positions.txt", 4, "field.vector.z")


@pytest.mark.parametrize("where", ["end", "middle"])
def test_extra_columns_are_ignored(trial_dir: Path, where: str) -> None:
    for file in FILES:
        path = trial_dir / file
        lines = read_lines(path)
        for number, line in enumerate(lines, start=1):
            cells = line.split(",")
            extra = "field.extra" if number == 1 else f"garbage{number}"
            cells.insert(len(cells) if where == "end" else 4, extra)
            replace_line(path, number, ",".join(cells))
    assert read_lines(trial_dir / "positions.txt")[1].count(",") == 7
    trial = read_trial(trial_dir, TRIAL, PAPER_FEATURES)
    np.testing.assert_array_equal(trial.features, expected_features(5))
    np.testing.assert_array_equal(trial.seq, [799, 800, 801, 802, 803])


def test_unused_columns_may_hold_anything(trial_dir: Path) -> None:
    set_cell(trial_dir / "forces.txt", 3, "field.wrench.torque.y", "nan")
    set_cell(trial_dir / "forces.txt", 4, "field.header.frame_id", '"')
    set_cell(trial_dir / "forces.txt", 6, "field.header.frame_id", '"')
    np.testing.assert_array_equal(read_trial(trial_dir, TRIAL, PAPER_FEATURES).features,
                                  expected_features(5))


# --- random corruption: RawDataError or a faithful parse, nothing else ----------------------

BASES: list[tuple[str, bytes]] = [
    ("positions.txt", topic_text("positions.txt", default_positions(4)).encode()),
    ("forces.txt", topic_text("forces.txt", default_forces(4), line_end="\r\n").encode()),
    ("f_ref.txt", topic_text("f_ref.txt", default_f_ref(4), trailing_blank_line=True).encode()),
]
SPECIAL = [",", "\n", "\r", '"', "-", ".", "e", "+", "0", "9", " ", "\t", "\x00", "#", "nan",
           "inf", "1e400", "True", "99999999999999999999", "%time", "\ufeff", "\u2028"]
piece = st.one_of(
    st.sampled_from(SPECIAL),
    st.characters(codec="utf-8"),
    st.text(max_size=6),
).map(str.encode) | st.binary(min_size=1, max_size=3)


@st.composite
def corrupted(draw: st.DrawFn) -> tuple[str, bytes]:
    file, data = draw(st.sampled_from(BASES))
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["insert", "delete", "dup_line", "drop_line", "cell"]))
        lines = data.split(b"\n")
        if kind == "insert":
            at = draw(st.integers(0, len(data)))
            data = data[:at] + draw(piece) + data[at:]
        elif kind == "delete" and data:
            at = draw(st.integers(0, len(data) - 1))
            data = data[:at] + data[at + draw(st.integers(1, 4)):]
        elif kind in ("dup_line", "drop_line"):
            at = draw(st.integers(0, len(lines) - 1))
            lines[at:at + 1] = [lines[at]] * (2 if kind == "dup_line" else 0)
            data = b"\n".join(lines)
        elif kind == "cell":
            at = draw(st.integers(0, len(lines) - 1))
            cells = lines[at].split(b",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(piece)
            lines[at] = b",".join(cells)
            data = b"\n".join(lines)
    return file, data


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("corrupted")


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=corrupted())
def test_corrupted_file_parses_faithfully_or_raises_raw_data_error(
    scratch: Path, case: tuple[str, bytes]
) -> None:
    file, data = case
    path = scratch / file
    path.write_bytes(data)
    columns = COLUMNS[file]
    text = data.decode("utf-8", errors="replace")
    n_lines = max(len(text.splitlines()), data.count(b"\n") + 1)
    try:
        topic = read_topic(path, "T", columns)
    except RawDataError as error:
        assert (error.trial, error.file) == ("T", file)
        assert error.line is None or 1 <= error.line <= n_lines
        assert str(error).startswith(f"trial T, {file}")
        return
    # A parse must keep every non-blank line after the header as one row, with its own values.
    lines = text.splitlines()
    numbered = [n for n, line in enumerate(lines, start=1) if line.strip()]
    np.testing.assert_array_equal(topic.line_numbers, numbered[1:])
    n = len(topic.line_numbers)
    assert topic.values.shape == (n, 3)
    assert len(topic.seq) == len(topic.time_ns) == len(topic.stamp_ns) == n
    assert np.isfinite(topic.values).all()
    assert (np.diff(topic.time_ns) >= 0).all() and (np.diff(topic.stamp_ns) >= 0).all()
    header = lines[numbered[0] - 1].split(",")
    for row, number in enumerate(topic.line_numbers):
        cells = lines[number - 1].split(",")
        assert int(cells[header.index("field.header.seq")]) == topic.seq[row]
        assert int(cells[header.index("%time")]) == topic.time_ns[row]
        for j, column in enumerate(columns):
            expected = float(cells[header.index(column)])
            assert abs(topic.values[row, j] - expected) <= np.spacing(abs(expected))


# --- the authors' real data -----------------------------------------------------------------


def test_real_trial_ending_with_a_blank_line(real_data: Path) -> None:
    """Skipped (by the real_data fixture of conftest.py) where ../shared/data is absent."""
    folder = real_data / "cutting_datasets" / "train" / "12_05" / "03"
    assert (folder / "positions.txt").read_bytes().endswith(b"0.173906444525\n\n")
    trial = read_trial(folder, "12_05/03", PAPER_FEATURES)
    topics = {file: read_topic(folder / file, "12_05/03", columns)
              for file, columns in PAPER_FEATURES.sources}
    assert [len(t.seq) for t in topics.values()] == [3052, 3052, 3052]
    assert topics["positions.txt"].line_numbers[-1] == 3053  # line 3054 is the blank one
    assert trial.features.shape == (3052, 9)
    assert (trial.seq[0], trial.seq[-1]) == (749, 3800)
    assert trial.stamp_ns[0] == 1589273497205858555
    np.testing.assert_array_equal(trial.features[0], [
        0.50004873798, -0.199247478537, 0.216815189291,
        -0.0772016298943, -0.776262928054, 1.65605113814,
        0.00974759605548, -1.53398886718, 2.20528443799])
    np.testing.assert_array_equal(trial.features[-1, :3],
                                  [0.498142424296, -0.192777601313, 0.173906444525])


def test_descriptions_not_utf8(tmp_path: Path) -> None:
    dataset(tmp_path)
    path = descriptions_path(tmp_path)
    path.write_bytes(path.read_bytes().replace(b"zucchini", b"zucch\xe9ni", 1))
    with pytest.raises(RawDataError) as caught:
        read_descriptions(path, OBJECTS)
    assert (caught.value.file, caught.value.line) == ("dataset_descriptions.csv", 2)
    assert caught.value.reason == "is not UTF-8 text"
