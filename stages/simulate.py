"""Stage simulate: the pushing trials (SIMULATED), written in the authors' raw file format,
and their frictionless replay (``--contact``) for the report's share of contact inhibition."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

from kinodyn.data.simulated_files import (
    CONTACT_FILE,
    DATASET_FOLDER,
    DEFAULT_PUSH,
    DESCRIPTIONS_FILE,
    write_pushing_dataset,
)
from kinodyn.data.simulator import PushParams
from kinodyn.pipeline.params import Params, SimulationParams
from kinodyn.pipeline.stage import run_stage


def push_params(settings: SimulationParams) -> PushParams:
    """The simulator's parameters: its defaults with the calibrated ``simulation.*`` values."""
    return replace(DEFAULT_PUSH, kp=settings.kp, command_delay_s=settings.command_delay_s,
                   velocity_lag_s=settings.velocity_lag_s,
                   tracking_damping=settings.tracking_damping,
                   viscous_friction=settings.viscous_friction,
                   force_noise_n=settings.force_noise_n,
                   force_noise_slope=settings.force_noise_slope,
                   position_noise_m=settings.position_noise_m, force_bias_n=settings.force_bias_n,
                   row_period_s=settings.row_period_s,
                   row_period_spread=settings.row_period_spread,
                   row_period_time_s=settings.row_period_time_s,
                   tick_clock_s=settings.tick_clock_s, missed_tick=settings.missed_tick)


def main(params: Params, root: Path, contact: Path) -> None:
    """Write ``root``/pushing_datasets/, ``root``/pushing_descriptions.csv and ``contact``
    (the frictionless replay, :func:`kinodyn.data.simulated_files.contact_table`)."""
    settings = params.simulation
    assert settings is not None  # the stage's params (dvc.yaml)
    staging = root / ".simulate.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    write_pushing_dataset(staging, seed=settings.seed, n_trials=settings.n_trials,
                          held_out=settings.held_out, params=push_params(settings),
                          replay=True)
    for name, target in ((DATASET_FOLDER, root / DATASET_FOLDER),
                         (DESCRIPTIONS_FILE, root / DESCRIPTIONS_FILE), (CONTACT_FILE, contact)):
        if target.is_dir():  # every one complete: move them into place
            shutil.rmtree(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        (staging / name).replace(target)
    staging.rmdir()


if __name__ == "__main__":
    run_stage(main, "root", "contact")
