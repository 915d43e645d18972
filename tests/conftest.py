"""Shared fixtures: where the authors' real data lies (../shared/data beside the project)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

import kinodyn  # noqa: F401  (first: pins the numerics before NumPy or torch loads)

PROJECT_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = PROJECT_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def real_data() -> Path:
    """The folder holding cutting_datasets/ and dataset_descriptions.csv."""
    if not (SHARED_DATA / "cutting_datasets").is_dir():
        pytest.skip(f"the authors' data is not at {SHARED_DATA} (see ../shared/data/README.md)")
    return SHARED_DATA


@pytest.fixture()
def one_torch_thread() -> Iterator[None]:
    """One torch thread for the test, as every stage sets; the previous count restored."""
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(previous)
