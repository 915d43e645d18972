"""``kinodyn calibrate [RAW_DIR] [DESCRIPTIONS]``: fit the real robot's
controller gain Kp, its command-to-velocity delay and its sensor's noise and clock from the
authors' cutting trials (:mod:`kinodyn.data.calibration`), and print them with the fits' R².

The numbers it prints are the ones recorded in ``conf/config.yaml`` (``simulation.calibration``)
and used by the pushing simulator; ``--trials`` also prints the per-trial fits.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from kinodyn.data.calibration import GAIN_TOLERANCE, MIN_R2, calibrate, real_trials
from kinodyn.failures import ArgumentParser
from kinodyn.pipeline.stage import setup_logging

logger = logging.getLogger("kinodyn.calibrate")
DEFAULT_RAW = Path("../shared/data/cutting_datasets")
DEFAULT_DESCRIPTIONS = Path("../shared/data/dataset_descriptions.csv")


def summary_lines(summary: dict[str, float]) -> list[str]:
    """The printed summary, one quantity a line."""
    s = summary
    return [
        f"Kp = {s['kp']:.4f} 1/s (median of {s['kp_trials']:.0f}/{s['trials']:.0f} trials "
        f"with R² >= {MIN_R2}; median R² = {s['kp_r2']:.5f})",
        f"command-to-velocity delay = {1000 * s['delay_s']:.0f} ms (median of "
        f"{s['delay_trials']:.0f}/{s['trials']:.0f} trials with R² >= {MIN_R2} and gain "
        f"within {GAIN_TOLERANCE:.0%} of 1; median R² = {s['delay_r2']:.5f})",
        f"sample spacing: median {1000 * s['spacing_median_s']:.2f} ms, 5-95 % "
        f"{1000 * s['spacing_p05_s']:.2f}-{1000 * s['spacing_p95_s']:.2f} ms",
        f"force noise: sigma {s['force_noise_n']:.4f} N, lag-1 autocorrelation "
        f"{s['force_noise_rho']:.3f}; force bias across trials {s['force_bias_n']:.3f} N",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn calibrate",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("raw_dir", nargs="?", type=Path, default=DEFAULT_RAW)
    parser.add_argument("descriptions", nargs="?", type=Path, default=DEFAULT_DESCRIPTIONS)
    parser.add_argument("--trials", action="store_true", help="print the per-trial fits too")
    args = parser.parse_args(argv)
    setup_logging()
    table, summary = calibrate(real_trials(args.raw_dir, args.descriptions))
    if args.trials:
        sys.stdout.write(table.to_string(index=False, float_format="%.4g") + "\n")
    sys.stdout.write("\n".join(summary_lines(summary)) + "\n")
    return 0

