"""Stage simulate: the pushing trials (SIMULATED), written in the authors' raw file format."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from kinodyn.data.simulator import DATASET_FOLDER, DESCRIPTIONS_FILE, write_pushing_dataset
from kinodyn.pipeline.params import load_params
from kinodyn.pipeline.stage import run_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--root", required=True, type=Path,
                        help=f"folder to hold {DATASET_FOLDER}/ and {DESCRIPTIONS_FILE}")
    args = parser.parse_args()
    settings = load_params()["simulation"]
    staging = args.root / ".simulate.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    write_pushing_dataset(staging, seed=int(settings["seed"]),
                          n_trials=int(settings["n_trials"]), held_out=settings["held_out"])
    for name in (DATASET_FOLDER, DESCRIPTIONS_FILE):  # both complete: move them into place
        target = args.root / name
        if target.is_dir():
            shutil.rmtree(target)
        (staging / name).replace(target)
    staging.rmdir()


if __name__ == "__main__":
    run_stage(main)
