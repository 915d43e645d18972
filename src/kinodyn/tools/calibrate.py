"""``kinodyn calibrate [RAW_DIR] [DESCRIPTIONS]``: fit the real robot's
controller gain Kp, its command-to-velocity delay and its sensor's noise and clock from the
authors' cutting trials (:mod:`kinodyn.data.calibration`), and print them with the fits' R²;
then the robot's per-axis, per-trial distributions (:mod:`kinodyn.data.robot_fit`: sensor noise
at rest, force spectrum in motion, row spacing, the windowed delay and gain under load), the
trials whose described Ka their motion contradicts, and how long the stalls last under the
dataset's label rule (``conf/dataset/cutting.yaml``'s for the real trials).

Of the first numbers, ``conf/config.yaml`` (``simulation``) records Kp and the force bias; the
pushing simulator's other robot and sensor values are fitted so that the per-axis
distributions it measures on the simulated files are the real ones. ``--trials`` also prints
the per-trial fits; ``--against DATASET`` runs the same per-axis estimators on that dataset's
raw files (``dataset.raw_dir``,
``descriptions`` and ``objects`` of ``conf/dataset/<DATASET>.yaml``, e.g. ``pushing`` once
``dvc repro simulate`` has written them) and prints both side by side.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kinodyn.data.calibration import GAIN_TOLERANCE, MIN_R2, calibrate, real_trials
from kinodyn.data.robot_fit import (
    AXES,
    KA_FACTOR,
    LONG_SPACING_S,
    REST_SPEED_M_S,
    SHORT_SPACING_S,
    SPECTRUM_BAND_HZ,
    inhibition_summary,
    robot_fits,
    robot_summary,
    robot_trials,
)
from kinodyn.errors import ConfigError
from kinodyn.failures import ArgumentParser
from kinodyn.pipeline.stage import setup_logging

logger = logging.getLogger("kinodyn.calibrate")
DEFAULT_RAW = Path("../shared/data/cutting_datasets")
DEFAULT_DESCRIPTIONS = Path("../shared/data/dataset_descriptions.csv")
DATASETS = Path("conf/dataset")
#: the dataset whose label rule and objects the real trials take
REAL_DATASET = "cutting"
#: label features that are a position axis, and the axis
POSITION_AXES = {"p_x": 0, "p_y": 1, "p_z": 2}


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


def _spread(entry: dict[str, Any], scale: float, digits: int) -> str:
    """A distribution as ``median [p25, p75]`` (scaled), or n/a where it has no value."""
    if not entry["n"]:
        return "n/a"
    return (f"{entry['median'] * scale:.{digits}f} [{entry['p25'] * scale:.{digits}f}, "
            f"{entry['p75'] * scale:.{digits}f}]")


def robot_lines(summaries: dict[str, dict[str, Any]]) -> list[str]:
    """The per-axis distributions of each named summary (:func:`robot_summary`), one quantity
    a line, the summaries side by side (``name: value``), then their flagged trials."""
    def line(label: str, value: Any) -> str:
        return f"{label}: " + "; ".join(f"{name} {value(s)}" for name, s in summaries.items())

    def per_axis(key: str, scale: float, digits: int) -> Any:
        return lambda s: " / ".join(_spread(s[key][axis], scale, digits) for axis in AXES) + \
            f" ({s[key]['x']['n']} trials)"

    band = f"{SPECTRUM_BAND_HZ[0]:.0f}-{SPECTRUM_BAND_HZ[1]:.0f} Hz"
    lines = [
        "per trial, median [25 %, 75 %] over trials; x / y / z:",
        line(f"force std in a 10-row block at rest (N; below {1000 * REST_SPEED_M_S:.1f} mm/s)",
             per_axis("force_rest", 1.0, 4)),
        line("position std in a 10-row block at rest (µm)", per_axis("position_rest", 1e6, 2)),
        line(f"force spectrum slope in motion ({band})", per_axis("slope", 1.0, 2)),
        line("row spacing (ms, each trial's median)",
             lambda s: f"{_spread(s['spacing_s'], 1000, 2)}, {1000 * s['spacing_s']['min']:.2f}"
                       f"-{1000 * s['spacing_s']['max']:.2f} ({s['spacing_s']['n']} trials)"),
        line("row spacing (ms, each trial's mean)",
             lambda s: _spread(s["mean_spacing_s"], 1000, 2)),
        line("a 10-row block's duration: coefficient of variation within a trial",
             lambda s: _spread(s["block_cv"], 1, 3)),
        line(f"share of spacings below {1000 * SHORT_SPACING_S:.1f} ms / above "
             f"{1000 * LONG_SPACING_S:.1f} ms",
             lambda s: f"{_spread(s['short_spacing'], 1, 2)} / {_spread(s['long_spacing'], 1, 3)}"),
        line("command-to-motion delay (ms; windowed cross-correlation of u_y and dp_y/dt)",
             lambda s: f"{_spread(s['delay_s'], 1000, 0)} ({s['delay_s']['n']} windows of "
                       f"{s['delay_s']['trials']} trials)"),
        line("motion / command gain in those windows",
             lambda s: f"{_spread(s['gain'], 1, 2)} ({s['gain']['n']} windows of "
                       f"{s['gain']['trials']} trials)"),
    ]
    for name, s in summaries.items():
        if not s["flagged"]:
            lines.append(f"{name}: every trial's motion agrees with its described Ka (within "
                         f"a factor {KA_FACTOR:.0f})")
        for flag in s["flagged"]:
            lines.append(f"{name}: {flag['trial']}: Ka {flag['ka']:g} described, "
                         f"{flag['ka_motion']:.4f} in its motion ({flag['gain']:.1f}x); its "
                         "gains are left out above")
    return lines


@dataclass(frozen=True)
class DatasetFiles:
    """A dataset's raw files and label rule, as ``conf/dataset/<name>.yaml`` names them:
    ``label_axis`` the position axis of ``label.feature`` (None where it is no position)."""

    raw_dir: Path
    descriptions: Path
    objects: tuple[str, ...]
    label_axis: int | None
    threshold: float


def dataset_files(name: str, datasets: Path = DATASETS) -> DatasetFiles:
    """The raw files and label rule of ``datasets/<name>.yaml`` (its ``dataset`` and
    ``label`` sections)."""
    path = datasets / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in datasets.glob("*.yaml")))
        raise ConfigError(f"{path}: no such dataset file (known: {known})")
    document = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    section, label = document.get("dataset") or {}, document.get("label") or {}
    missing = [f"dataset.{key}" for key in ("raw_dir", "descriptions", "objects")
               if key not in section] + [f"label.{key}" for key in ("feature", "threshold")
                                         if key not in label]
    if missing:
        raise ConfigError(f"{path}: no {', '.join(missing)}")
    return DatasetFiles(Path(section["raw_dir"]), Path(section["descriptions"]),
                        tuple(section["objects"]), POSITION_AXES.get(label["feature"]),
                        float(label["threshold"]))


def inhibition_line(summaries: dict[str, dict[str, float] | None]) -> str:
    """The inhibited share and run lengths of each source (n/a where its label is no
    position)."""
    parts = []
    for name, found in summaries.items():
        if found is None:
            parts.append(f"{name} n/a")
            continue
        trials = found["trial_share"]
        parts.append(f"{name} {found['share']:.1%} of the blocks (per trial "
                     f"{_spread(trials, 100, 0)} %), runs {found['median']:.0f} / "
                     f"{found['p90']:.0f} blocks (median / 90 %), {found['single']:.0%} of "
                     f"{found['runs']} runs one block long")
    return "inhibited blocks, under each dataset's label rule: " + "; ".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="kinodyn calibrate",
                            description=__doc__.split("\n\n")[0])
    parser.add_argument("raw_dir", nargs="?", type=Path, default=DEFAULT_RAW)
    parser.add_argument("descriptions", nargs="?", type=Path, default=DEFAULT_DESCRIPTIONS)
    parser.add_argument("--trials", action="store_true", help="print the per-trial fits too")
    parser.add_argument("--against", metavar="DATASET",
                        help="also measure this dataset's raw files (conf/dataset/<DATASET>.yaml)")
    args = parser.parse_args(argv)
    setup_logging()
    real = dataset_files(REAL_DATASET)
    sources = {"real": DatasetFiles(args.raw_dir, args.descriptions, real.objects,
                                    real.label_axis, real.threshold)}
    if args.against:  # a misnamed dataset fails before the fits, not after
        sources[args.against] = dataset_files(args.against)
    table, summary = calibrate(real_trials(args.raw_dir, args.descriptions))
    if args.trials:
        sys.stdout.write(table.to_string(index=False, float_format="%.4g") + "\n")
    sys.stdout.write("\n".join(summary_lines(summary)) + "\n")
    summaries, inhibition = {}, {}
    for name, files in sources.items():
        trials = robot_trials(files.raw_dir, files.descriptions, files.objects)
        per_trial, windows = robot_fits(trials)
        if args.trials:
            sys.stdout.write(f"{name}:\n" + per_trial.to_string(index=False, float_format="%.4g")
                             + "\n")
        summaries[name] = robot_summary(per_trial, windows)
        inhibition[name] = (None if files.label_axis is None else
                            inhibition_summary(trials, files.label_axis, files.threshold))
    sys.stdout.write("\n".join([*robot_lines(summaries), inhibition_line(inhibition)]) + "\n")
    return 0
