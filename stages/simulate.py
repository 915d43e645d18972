"""Stage simulate: the pushing trials (SIMULATED), written in the authors' raw file format."""

from __future__ import annotations

import shutil
from pathlib import Path

from kinodyn.data.simulated_files import (
    DATASET_FOLDER,
    DESCRIPTIONS_FILE,
    write_pushing_dataset,
)
from kinodyn.pipeline.stage import run_stage
from kinodyn.pipeline.vocabulary import Params


def main(params: Params, root: Path) -> None:
    """Write ``root``/pushing_datasets/ and ``root``/pushing_descriptions.csv (simulation.*)."""
    settings = params.simulation
    assert settings is not None  # the stage's params (dvc.yaml)
    staging = root / ".simulate.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    write_pushing_dataset(staging, seed=settings.seed, n_trials=settings.n_trials,
                          held_out=settings.held_out)
    for name in (DATASET_FOLDER, DESCRIPTIONS_FILE):  # both complete: move them into place
        target = root / name
        if target.is_dir():
            shutil.rmtree(target)
        (staging / name).replace(target)
    staging.rmdir()


if __name__ == "__main__":
    run_stage(main, "root")
