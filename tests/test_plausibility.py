"""Ingest's checks of the values themselves: implausible cells stop it, seq gaps are warned of."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
from rawfactory import (
    OBJECTS,
    data_line,
    descriptions_path,
    minimal_trials,
    replace_line,
    set_cell,
    write_dataset,
)

from kinodyn.data.ingest import ingest
from kinodyn.data.plausibility import Reference, plausible_limits, seq_gaps
from kinodyn.errors import ConfigError, RawDataError
from kinodyn.names.features import PAPER_FEATURES, layout_from_params

OPTIONS = {"objects": OBJECTS, "unknown_object_fold": "zucchini"}
PAPER = {**OPTIONS, "layout": PAPER_FEATURES}  # the paper's nine features
N_ROWS = 400  # 3 trials x 400 rows: one wild cell barely moves the 99.9th percentile
F_Y = "field.wrench.force.y"


def dataset(root: Path) -> Path:
    return write_dataset(root, minimal_trials(n_rows=N_ROWS))


def set_force(raw_dir: Path, trial: str, row: int, text: str) -> None:
    """Set F_y of ``row`` in every copy of ``trial`` (a trial sits in several split folders)."""
    for path in sorted(raw_dir.glob(f"*/{trial}/forces.txt")):
        set_cell(path, data_line(row), F_Y, text)


def test_the_default_bound_is_1e3_times_the_spread():
    # F_y of row i is 1 + 0.5 i in each of the 3 trials: median 100.75, absolute deviations
    # 0.25, 0.75, ..., 99.75 (each three times); their 99.9th percentile is 99.75 (the top 3
    # are equal), so a value more than 99 750 from 100.75 is implausible.
    values = np.tile(1 + 0.5 * np.arange(N_ROWS), 3)
    deviation = np.abs(values - np.median(values))
    assert np.median(values) == 100.75
    assert np.percentile(deviation, 99.9) == 99.75


# Each value replaces one on the same side of the median, which thus stays 100.75, and lies
# past the six deviations of 99.75 (rows 0 and 399), so the 99.9th percentile (between the
# 1198th and 1199th of the 1200 sorted deviations) stays 99.75: the bound is 99 750.
@pytest.mark.parametrize(("row", "value", "accepted"), [
    (390, "1e308", False),  # F_y 196 before
    (10, "-99900", False),  # F_y 6 before: 100 000.75 from the median
    (390, "99850", True),   # 99 749.25 from the median
    (10, "-99640", True),   # 99 740.75
])
def test_a_wild_force_stops_ingest_at_its_cell(tmp_path: Path, row: int, value: str,
                                              accepted: bool):
    raw_dir = dataset(tmp_path)
    set_force(raw_dir, "12_05/01", row, value)
    if accepted:  # within the bound: kept as it is
        result = ingest(raw_dir, descriptions_path(tmp_path), **PAPER)
        rows = result.rows[result.rows["trial"] == "12_05/01"]
        assert rows["F_y"].iat[row] == float(value)
        return
    with pytest.raises(RawDataError) as caught:
        ingest(raw_dir, descriptions_path(tmp_path), **PAPER)
    error = caught.value
    assert (error.trial, error.file, error.line, error.column) == (
        "12_05/01", "forces.txt", row + 2, F_Y)
    assert str(error) == (
        f"trial 12_05/01, forces.txt, line {row + 2}, column '{F_Y}': implausible F_y value "
        f"{float(value)!r}: more than 1000 x the 99.9th percentile (99.75) of the absolute "
        "deviations from the median (100.75) of every trial; set dataset.features[4].bounds "
        "if it is real")


def test_configured_bounds_replace_the_default(tmp_path: Path):
    raw_dir = dataset(tmp_path)
    entries = PAPER_FEATURES.to_params()
    entries[4]["bounds"] = [0, 150]  # F_y: 1 + 0.5 i reaches 200.5 at row 399
    layout = layout_from_params(entries)
    with pytest.raises(RawDataError) as caught:
        ingest(raw_dir, descriptions_path(tmp_path), **OPTIONS, layout=layout)
    # the first row past 150: 1 + 0.5 i > 150 at i = 299, line 301 of the first trial
    assert (caught.value.trial, caught.value.line, caught.value.column) == (
        "06_05/01", 301, F_Y)
    assert "implausible F_y value 150.5: outside dataset.features[4].bounds [0, 150]" in str(
        caught.value)
    entries[4]["bounds"] = [-1e9, 1e9]  # a generous bound accepts what the default would not
    set_force(raw_dir, "12_05/01", 10, "5e8")
    result = ingest(raw_dir, descriptions_path(tmp_path), **OPTIONS,
                    layout=layout_from_params(entries))
    assert result.rows["F_y"].max() == 5e8


@pytest.mark.parametrize("bounds", [[1, 1], [2, 1], [0], [0, float("inf")], "0,1", [True, 2]])
def test_malformed_bounds_are_config_errors(bounds):
    entries = PAPER_FEATURES.to_params()
    entries[4]["bounds"] = bounds
    with pytest.raises(ConfigError, match=r"dataset.features\[4\].bounds must be \[low, high\]"):
        layout_from_params(entries)


def test_bounds_round_trip_and_the_paper_layout_has_none():
    assert all("bounds" not in entry for entry in PAPER_FEATURES.to_params())
    entries = PAPER_FEATURES.to_params()
    entries[0]["bounds"] = [-1, 2]
    layout = layout_from_params(entries)
    assert layout.features[0].bounds == (-1.0, 2.0)
    assert layout.to_params() == entries


def test_seq_gaps():
    assert seq_gaps(np.array([5, 6, 7, 9, 10, 10, 11])).tolist() == [2, 4]
    assert seq_gaps(np.array([1])).tolist() == []


def test_a_seq_gap_is_a_warning_naming_trial_rows_and_lines(tmp_path: Path, caplog):
    raw_dir = dataset(tmp_path)
    for folder in raw_dir.glob("*/06_05/02"):  # a dropped message: row 20, from every file
        for file in ("positions.txt", "forces.txt", "f_ref.txt"):
            replace_line(folder / file, data_line(20), None)
    with caplog.at_level(logging.WARNING, logger="kinodyn.data.ingest"):
        result = ingest(raw_dir, descriptions_path(tmp_path), **PAPER)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    # seq starts at 799: row 19 holds seq 818, the next row (once row 20) seq 820
    assert warnings == [
        "trial 06_05/02, positions.txt: field.header.seq is not consecutive at 1 place(s): "
        "rows 19-20 (lines 21-22): 818 -> 820; the rows are kept as they are, so blocks span "
        "the gap"]
    assert result.trials["n_rows"].tolist() == [N_ROWS, N_ROWS - 1, N_ROWS]


# F_x is 0.0 on every row: its spread is 0. Its group's (force) largest spread, F_y's 99.75,
# stands in: a value more than 99 750 from the median 0 is implausible. One wild cell of 1200
# leaves F_x's 99.9th percentile at 0.
@pytest.mark.parametrize(("value", "accepted"), [("1e300", False), ("-99751", False),
                                                 ("99700", True)])
def test_a_glitch_in_a_feature_of_zero_spread_is_bounded_by_its_groups_spread(
        tmp_path: Path, value: str, accepted: bool):
    raw_dir = dataset(tmp_path)
    for path in sorted(raw_dir.glob("*/12_05/01/forces.txt")):
        set_cell(path, data_line(10), "field.wrench.force.x", value)
    if accepted:
        result = ingest(raw_dir, descriptions_path(tmp_path), **PAPER)
        assert result.rows["F_x"].max() == 99700.0
        return
    with pytest.raises(RawDataError) as caught:
        ingest(raw_dir, descriptions_path(tmp_path), **PAPER)
    assert str(caught.value) == (
        f"trial 12_05/01, forces.txt, line 12, column 'field.wrench.force.x': implausible F_x "
        f"value {float(value)!r}: more than 1000 x the largest spread of its group 'force' "
        "(99.75; its own is 0) from the median (0) of every trial; set "
        "dataset.features[3].bounds if it is real")


def test_a_constant_group_falls_back_to_the_centre_then_to_one_unit():
    # p_x and F_x have zero spread: their groups' largest spreads (p_y's 0.01, F_y's 99.75)
    # stand in; u_x and u_y too, by u_z's 0.5; with u_z constant as well, each input falls
    # back to its centre's magnitude (u_y: 1.5, u_z: 20.95) or, at a centre of 0 (u_x), 1 unit
    layout = layout_from_params(PAPER_FEATURES.to_params())
    center = np.array([0.5, 0.1, 0.2, 0.0, 100.75, -51.875, 0.0, -1.5, 20.95])
    spread = np.array([0.0, 0.01, 0.001, 0.0, 99.75, 49.875, 0.0, 0.0, 0.5])
    reference = Reference(center, spread, "s ({spread})", "median", "of x")
    assert plausible_limits(layout, reference).radius.tolist() == [
        10.0, 10.0, 1.0, 99750.0, 99750.0, 49875.0, 500.0, 500.0, 500.0]
    spread[8] = 0.0
    limits = plausible_limits(layout, reference)
    assert limits.radius[6:].tolist() == [1000.0, 1500.0, 20950.0]
    assert limits.rules[6:] == tuple(
        f"more than 1000 x {scale} from the median ({c}) of x; set dataset.features[{i}].bounds "
        "if it is real" for i, c, scale in (
            (6, 0, "1 unit (the feature and its group have no spread)"),
            (7, -1.5, "the magnitude of the median (1.5; no spread)"),
            (8, 20.95, "the magnitude of the median (20.95; no spread)")))
