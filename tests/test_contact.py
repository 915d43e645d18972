"""The report's share of inhibited blocks caused by contact (kinodyn.report.contact), on a
hand-made table of two trials of 40 rows (blocks of 10: three relative blocks each)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinodyn.pipeline.artifacts import write_npz
from kinodyn.report.contact import block_counts, contact_section, contact_shares, read_contact


def steps(levels: list[float]) -> np.ndarray:
    """``(40,)`` positions constant over each raw block of 10 rows."""
    return np.repeat(np.asarray(levels), 10)


TABLE = {
    "trial": np.array(["05_10/12", "05_10/03"]),
    "surface": np.array(["sandpaper", "felt"]),
    "added_mass_g": np.array([645, 0], dtype=np.int64),
    # trial 0 stalls in relative block 1 (raw block 2) with friction only; trial 1 rests in
    # relative block 1 with and without friction
    "p_y": np.stack([steps([0.0, 1e-3, 1e-3, 2e-3]), steps([0.0, 1e-3, 1e-3, 2e-3])]),
    "p_y_frictionless": np.stack([steps([0.0, 1e-3, 2e-3, 3e-3]),
                                  steps([0.0, 1e-3, 1.00005e-3, 2e-3])]),
}


def test_block_counts_per_trial() -> None:
    counts = block_counts(TABLE, 10, 8e-5)
    assert counts[["blocks", "inhibited", "frictionless", "caused"]].values.tolist() == [
        [3, 1, 0, 1], [3, 1, 1, 0]]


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
                            ("sandpaper", "felt"))
    text = "\n".join(lines)
    assert "inhibited in 16.7% of their blocks, against 33.3% with it, and 50%" in text
    assert "| sandpaper | 645 | 1 | 3 | 0.333 | 0.000 | 1.000 |" in text
