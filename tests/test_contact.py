"""The report's share of inhibited blocks caused by contact and their causes
(kinodyn.report.contact), on hand-made tables: two trials of 40 rows (blocks of 10: three
relative blocks each), and one of 70 rows whose six relative blocks have every cause."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinodyn.learn.baselines import RowsF1
from kinodyn.pipeline.artifacts import write_npz
from kinodyn.report.contact import (
    block_causes,
    block_counts,
    cause_table,
    contact_section,
    contact_shares,
    read_contact,
)


def steps(levels: list[float]) -> np.ndarray:
    """``(40,)`` positions constant over each raw block of 10 rows."""
    return np.repeat(np.asarray(levels), 10)


TABLE = {
    "trial": np.array(["05_10/12", "05_10/03"]),
    "surface": np.array(["sandpaper", "felt"]),
    "added_mass_g": np.array([645, 0], dtype=np.int64),
    "rows": np.array([40, 40], dtype=np.int64),
    # trial 0 stalls in relative block 1 (raw block 2) with friction only; trial 1 rests in
    # relative block 1 with and without friction
    "p_y": np.stack([steps([0.0, 1e-3, 1e-3, 2e-3]), steps([0.0, 1e-3, 1e-3, 2e-3])]),
    "p_y_frictionless": np.stack([steps([0.0, 1e-3, 2e-3, 3e-3]),
                                  steps([0.0, 1e-3, 1.00005e-3, 2e-3])]),
}


def hidden_state(n_trials: int, n_rows: int) -> dict[str, np.ndarray]:
    """A hidden state in which every box is stuck in one phase over every row."""
    return {"time_s": np.tile(np.arange(n_rows) * 0.005, (n_trials, 1)),
            "stuck": np.ones((n_trials, n_rows), dtype=bool),
            "box_velocity": np.zeros((n_trials, n_rows)),
            "contact_force": np.zeros((n_trials, n_rows)),
            "static_limit": np.ones((n_trials, n_rows)), "v_d": np.zeros((n_trials, n_rows)),
            "phase": np.zeros((n_trials, n_rows), dtype=np.int8),
            "ramp_end": np.zeros((n_trials, n_rows), dtype=bool)}


TABLE.update(hidden_state(2, 40))


def every_cause() -> dict[str, np.ndarray]:
    """One trial of 70 rows. Relative block k (raw block k + 1) is read at row 10 k + 19:
    inhibited are k = 0, 1 (levels 0, 0, 0), 3, 4, 5 (1 mm, then 0.05 mm on: under 0.08 mm);
    k = 2 moves 1 mm. Rows 0-24 rest, the phase runs from 25 with its final ramp at 65-69; the
    box is stuck at 0-30 (row 29: not slid since the phase began), slides at 31-40, is stuck
    at 41-52 (row 49: after sliding) and slides from 53 (row 59)."""
    state = hidden_state(1, 70)
    state["phase"][0, :25] = -1
    state["ramp_end"][0, 65:] = True
    state["stuck"][0, 31:41] = False
    state["stuck"][0, 53:] = False
    levels = [0.0, 0.0, 0.0, 1e-3, 1e-3, 1.05e-3, 1.05e-3]
    return {"trial": np.array(["05_10/01"]), "surface": np.array(["cork"]),
            "added_mass_g": np.array([0], dtype=np.int64), "rows": np.array([70]),
            "p_y": np.repeat(levels, 10)[None, :], "p_y_frictionless": np.zeros((1, 70)),
            **state}


def test_each_inhibited_block_gets_its_cause() -> None:
    assert block_causes(every_cause(), 0, 10, 8e-5).tolist() == [
        "rest", "break-away", "", "re-stick", "slow sliding", "ramp end"]


def test_the_cause_table_counts_blocks_and_runs_by_their_first_block() -> None:
    table = cause_table(every_cause(), 10, 8e-5)
    assert table["cause"].tolist() == ["rest", "ramp end", "break-away", "re-stick",
                                       "slow sliding", "all"]
    assert table["inhibited blocks"].tolist() == [1, 1, 1, 1, 1, 5]
    assert table["share of inhibited"].tolist() == [0.2] * 5 + [1.0]
    # two runs: blocks 0-1 (rest, 2 long) and 3-5 (re-stick, 3 long)
    assert table["runs"].tolist() == [1, 0, 0, 1, 0, 2]
    assert table.loc[[0, 3, 5], "median run"].tolist() == [2.0, 3.0, 2.5]
    assert table.loc[5, "90 % run"] == pytest.approx(2.9)
    assert table.loc[5, "single-block runs"] == 0.0
    assert np.isnan(table.loc[1, "median run"])  # no run starts at a ramp end


def test_block_counts_per_trial() -> None:
    counts = block_counts(TABLE, 10, 8e-5)
    assert counts[["blocks", "inhibited", "frictionless", "caused"]].values.tolist() == [
        [3, 1, 0, 1], [3, 1, 1, 0]]


def test_a_trial_shorter_than_the_table_counts_its_own_rows() -> None:
    # trial 1 ticked 30 times: its last raw block is NaN padding, not a block; its relative
    # blocks are 0 (raw block 1, 1 mm on) and 1 (raw block 2, the rest at 1 mm)
    short = dict(TABLE, rows=np.array([40, 30]))
    for name in ("p_y", "p_y_frictionless"):
        short[name] = TABLE[name].copy()
        short[name][1, 30:] = np.nan
    counts = block_counts(short, 10, 8e-5)
    assert counts[["blocks", "inhibited", "frictionless", "caused"]].values.tolist() == [
        [3, 1, 0, 1], [2, 1, 1, 0]]
    assert block_causes(short, 1, 10, 8e-5).tolist() == ["", "break-away"]


def test_shares_per_surface_and_mass() -> None:
    shares = contact_shares(TABLE, 10, 8e-5, ("cork", "sandpaper", "felt"))
    assert shares["surface"].tolist() == ["sandpaper", "felt", "all"]  # cork has no trial
    assert shares["added mass (g)"].tolist() == [645, 0, "all"]
    assert shares["inhibited"].tolist() == pytest.approx([1 / 3, 1 / 3, 2 / 6])
    assert shares["frictionless"].tolist() == pytest.approx([0.0, 1 / 3, 1 / 6])
    assert shares["caused by contact"].tolist() == pytest.approx([1.0, 0.0, 0.5])


def test_a_group_without_inhibition_has_no_share() -> None:
    moving = dict(TABLE, p_y=TABLE["p_y_frictionless"][[0, 0]])
    shares = contact_shares(moving, 10, 8e-5, ("sandpaper", "felt"))
    assert np.isnan(shares["caused by contact"].iloc[0])


def test_the_section_reads_the_stage_file(tmp_path: Path) -> None:
    write_npz(tmp_path / "contact.npz", TABLE)
    lines = contact_section(read_contact(tmp_path / "contact.npz"), 10, 8e-5,
                            ("sandpaper", "felt"),
                            lateral=RowsF1((0.5, 0.25), ((0.375, 0.125), (0.5, 0.125))))
    text = "\n".join(lines)
    assert "inhibited in 16.7% of their blocks, against 33.3% with it; 50%" in text
    assert "| sandpaper | 645 | 1 | 3 | 0.333 | 0.000 | 1.000 |" in text
    # both inhibited blocks are read at row 29: stuck in the phase since it began
    assert "| break-away | 2 | 1 | 2 | 1 | 1 | 1 |" in text
    assert "the 2 runs last 1 blocks at the median" in text
    # the chance gaps 0.25 and 0.375: their mean 0.3125, beyond which the rows' 0.25 lies -0.06
    assert ("training F1 C=1 of 0.50 and a test F1 C=1 of 0.25, a gap of 0.25. With the labels "
            "permuted, so that no feature says anything of them, the same trees open a gap of "
            "0.31 (0.25-0.38 over 2 permutations)") in text
    assert "The gap beyond that chance level, -0.06, is what these rows" in text
