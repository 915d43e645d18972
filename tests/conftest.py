"""Shared fixtures: where the authors' real data lies (../shared/data beside the project)."""

from __future__ import annotations

from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = PROJECT_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def real_data() -> Path:
    """The folder holding cutting_datasets/ and dataset_descriptions.csv."""
    if not (SHARED_DATA / "cutting_datasets").is_dir():
        pytest.skip(f"the authors' data is not at {SHARED_DATA} (see ../shared/data/README.md)")
    return SHARED_DATA
