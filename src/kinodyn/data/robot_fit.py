"""What a trial's rows say about its robot and sensors, per trial and per axis: the numbers a
simulated robot must match, measured alike on the real trials and on the simulated files
(``kinodyn calibrate``, ``--against``).

Every quantity is computed per trial and reported as a distribution over trials (median and
quartiles), never pooled into one number:

- **Speed**: a 10-row block's speed on an axis is the least-squares slope of its position
  against its stamps over the block and its two neighbours (30 rows), which the position noise
  of either robot moves by less than 0.03 mm/s.
- **At rest**: a block whose speed is below :data:`REST_SPEED_M_S` (0.2 mm/s, an eighth of the
  labels' motion thresholds) on every axis. Per trial and axis, the median over its rest blocks
  of the standard deviation, within the block, of the force's and the position's residual from
  a straight line in time (trials with fewer than :data:`MIN_REST_BLOCKS` rest blocks have
  none).
- **In motion**: rows of blocks whose speed is at least :data:`MOTION_SPEED_M_S` (1 mm/s) on
  some axis, in runs of at least :data:`SPECTRUM_ROWS` rows, interpolated on a uniform grid of
  the trial's median row spacing. Per axis, Welch's power spectrum of the force (segments of
  :data:`SPECTRUM_ROWS` rows, Hann window, linear detrend; scipy), averaged over the runs, and
  the slope of log power against log frequency fitted over :data:`SPECTRUM_BAND_HZ` (5-50 Hz,
  inside the Nyquist band of 3 ms and 6 ms rows alike): -1 for 1/f noise, 0 for white noise.
- **Row spacing**: per trial the median and the mean difference of consecutive header stamps,
  the shares of the differences below :data:`SHORT_SPACING_S` (one tick of the real rows'
  3 ms clock) and above :data:`LONG_SPACING_S` (a missed tick), and the coefficient of
  variation of a block's duration (its rows' last stamp minus the previous block's last).
- **Command-to-motion delay and gain**: on a 2 ms grid, the y velocity (the position smoothed
  by a centred 10 ms mean, then differentiated) against the commanded velocity
  ``u = Ka (f_s - f_ref)`` (y) smoothed alike (so the smoothing scales neither), in 1 s
  windows every 0.5 s. A window's delay is the lag in
  0 .. 300 ms of the largest correlation of velocity and lagged command; it counts when that
  correlation is at least :data:`MIN_CORRELATION` and the lag is not at an end of the range (a
  maximum at an end is no peak). Its gain is the least-squares slope of velocity on the lagged
  command: the share of the commanded motion the robot makes, under load below 1.
- **Inhibition**: the relative blocks inhibited as the labels have them (a block whose label
  position, relative to the block before, is within the threshold at its last row;
  :func:`kinodyn.data.labels.inhibited_blocks`), their share of the trial's blocks, and the
  lengths of their runs: how long a stall lasts, and how many last one block (a flicker no model
  can foresee H blocks ahead).
- **Descriptions against motion**: a trial's Ka in its motion is its described Ka times its
  median window gain; a trial whose two differ by more than a factor :data:`KA_FACTOR` (4) is
  flagged, and its gains are left out of the gain's distribution (its delay, scale-free, stays).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.signal import welch

from kinodyn.data.blocks import relative_blocks
from kinodyn.data.calibration import VECTOR, WRENCH, Y
from kinodyn.data.descriptions import read_descriptions
from kinodyn.data.ingest import read_topic
from kinodyn.data.labels import inhibited_blocks

logger = logging.getLogger(__name__)

BLOCK_ROWS = 10
SPEED_BLOCKS = 3
REST_SPEED_M_S = 2e-4
MOTION_SPEED_M_S = 1e-3
MIN_REST_BLOCKS = 3
#: A spacing below it is one tick of the real rows' 3 ms clock; above the other, a missed tick (s).
SHORT_SPACING_S = 0.0045
LONG_SPACING_S = 0.0075
SPECTRUM_ROWS = 256
SPECTRUM_BAND_HZ = (5.0, 50.0)
GRID_S = 0.002
SMOOTH_S = 0.010
WINDOW_S = 1.0
HOP_S = 0.5
MAX_LAG_S = 0.3
MIN_CORRELATION = 0.8
KA_FACTOR = 4.0
AXES = ("x", "y", "z")


@dataclass(frozen=True)
class RobotTrial:
    """One trial's rows: ``stamp_s`` ``(R,)`` (header stamps from 0), ``p``, ``f_s``, ``f_ref``
    ``(R, 3)`` (m, N, N) and its described ``ka`` (m/(s N))."""

    trial_id: str
    ka: float
    stamp_s: np.ndarray
    p: np.ndarray
    f_s: np.ndarray
    f_ref: np.ndarray


def robot_trials(raw_dir: Path, descriptions: Path,
                 objects: Sequence[str]) -> list[RobotTrial]:
    """Every described trial ``raw_dir/<folder>/<day>/<trial>`` (any split folder), in id
    order; a trial in two folders (the generalisation copies) is read once."""
    table = read_descriptions(descriptions, objects)
    ka = dict(zip(table["trial"], table["Ka"], strict=True))
    found: dict[str, Path] = {}
    for folder in sorted(raw_dir.glob("*/*/*")):
        trial_id = f"{folder.parent.name}/{folder.name}"
        if folder.is_dir() and trial_id in ka and np.isfinite(ka[trial_id]):
            found.setdefault(trial_id, folder)
    trials = []
    for trial_id, folder in sorted(found.items()):
        p = read_topic(folder / "positions.txt", trial_id, VECTOR)
        f = read_topic(folder / "forces.txt", trial_id, WRENCH)
        r = read_topic(folder / "f_ref.txt", trial_id, VECTOR)
        trials.append(RobotTrial(trial_id, float(ka[trial_id]),
                                 (p.stamp_ns - p.stamp_ns[0]) * 1e-9, p.values, f.values,
                                 r.values))
    return trials


def _blocks(values: np.ndarray) -> np.ndarray:
    """``(R, 3)`` rows -> ``(R // 10, 10, 3)`` whole blocks (a last partial block dropped)."""
    whole = len(values) // BLOCK_ROWS * BLOCK_ROWS
    return values[:whole].reshape(-1, BLOCK_ROWS, values.shape[1])


def _slopes(stamps: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Least-squares slope of each ``(N, R, K)`` window's values against its ``(N, R)`` stamps:
    ``(N, K)``."""
    t = stamps - stamps.mean(axis=1, keepdims=True)
    centred = values - values.mean(axis=1, keepdims=True)
    return np.einsum("nr,nrk->nk", t, centred) / (t**2).sum(axis=1)[:, None]


def block_speeds(trial: RobotTrial) -> np.ndarray:
    """Each whole block's speed per axis ``(B, 3)`` m/s (module doc; the first and last block
    over the two blocks they have)."""
    positions, stamps = _blocks(trial.p), _blocks(trial.stamp_s[:, None])[..., 0]
    speeds = np.empty((len(positions), 3))
    half = SPEED_BLOCKS // 2
    for b in range(len(positions)):
        window = slice(max(b - half, 0), min(b + half + 1, len(positions)))
        speeds[b] = _slopes(stamps[window].reshape(1, -1),
                            positions[window].reshape(1, -1, 3))[0]
    return speeds


def _residual_std(stamps: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Std (ddof 2) of each ``(N, R, K)`` window's residual from its own line in time."""
    t = stamps - stamps.mean(axis=1, keepdims=True)
    centred = values - values.mean(axis=1, keepdims=True)
    residual = centred - _slopes(stamps, values)[:, None, :] * t[..., None]
    return np.sqrt((residual**2).sum(axis=1) / (values.shape[1] - 2))


def rest_noise(trial: RobotTrial) -> tuple[int, np.ndarray, np.ndarray]:
    """``(n rest blocks, force std (3,) N, position std (3,) m)`` (module doc); NaN where the
    trial has fewer than :data:`MIN_REST_BLOCKS` rest blocks."""
    rest = (np.abs(block_speeds(trial)) < REST_SPEED_M_S).all(axis=1)
    if rest.sum() < MIN_REST_BLOCKS:
        return int(rest.sum()), np.full(3, np.nan), np.full(3, np.nan)
    stamps = _blocks(trial.stamp_s[:, None])[rest, :, 0]
    return (int(rest.sum()),
            np.median(_residual_std(stamps, _blocks(trial.f_s)[rest]), axis=0),
            np.median(_residual_std(stamps, _blocks(trial.p)[rest]), axis=0))


def _runs(flags: np.ndarray, min_length: int) -> list[tuple[int, int]]:
    """``[start, end)`` of the runs of True in ``flags`` at least ``min_length`` long."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)
            if b - a >= min_length]


def spectrum_slopes(stamp_s: np.ndarray, values: np.ndarray, moving: np.ndarray) -> np.ndarray:
    """Per column of ``values`` ``(R, K)``: the log-log slope of its Welch spectrum over the runs
    of ``moving`` ``(R,)`` rows (module doc) -> ``(K,)``, NaN when no run is long enough."""
    spacing = float(np.median(np.diff(stamp_s)))
    grid = np.arange(stamp_s[0], stamp_s[-1], spacing)
    on_grid = np.interp(grid, stamp_s, moving.astype(np.float64)) > 0.5
    runs = _runs(on_grid, SPECTRUM_ROWS)
    if not runs:
        return np.full(values.shape[1], np.nan)
    slopes = []
    for column in range(values.shape[1]):
        series = np.interp(grid, stamp_s, values[:, column])
        spectra = []
        for start, end in runs:
            frequency, power = welch(series[start:end], fs=1.0 / spacing,
                                     nperseg=SPECTRUM_ROWS, detrend="linear")
            spectra.append(power)
        band = (frequency >= SPECTRUM_BAND_HZ[0]) & (frequency <= SPECTRUM_BAND_HZ[1])
        mean = np.mean(spectra, axis=0)
        slopes.append(np.polyfit(np.log(frequency[band]), np.log(mean[band]), 1)[0])
    return np.asarray(slopes)


def motion_slopes(trial: RobotTrial) -> np.ndarray:
    """The force spectrum slope per axis in motion ``(3,)`` (module doc)."""
    moving = np.repeat((np.abs(block_speeds(trial)) >= MOTION_SPEED_M_S).any(axis=1),
                       BLOCK_ROWS)
    rows = len(moving)
    return spectrum_slopes(trial.stamp_s[:rows], trial.f_s[:rows], moving)


def delay_windows(stamp_s: np.ndarray, position: np.ndarray, command: np.ndarray
                  ) -> pd.DataFrame:
    """The windows that count (module doc): ``start_s``, ``delay_s``, ``correlation``,
    ``gain``; ``position`` (m) and ``command`` (m/s) ``(R,)`` of one axis."""
    grid = np.arange(0.0, stamp_s[-1], GRID_S)
    kernel = np.ones(int(round(SMOOTH_S / GRID_S))) / round(SMOOTH_S / GRID_S)
    p = np.convolve(np.interp(grid, stamp_s, position), kernel, mode="same")
    u = np.convolve(np.interp(grid, stamp_s, command), kernel, mode="same")
    velocity = np.gradient(p, GRID_S)
    n, lags = int(round(WINDOW_S / GRID_S)), int(round(MAX_LAG_S / GRID_S))
    commands = np.lib.stride_tricks.sliding_window_view(u, n)
    rows = []
    for start in range(lags, len(grid) - n, int(round(HOP_S / GRID_S))):
        v = velocity[start : start + n]
        lagged = commands[start - lags : start + 1][::-1]  # row k: the command k steps earlier
        centred = lagged - lagged.mean(axis=1, keepdims=True)
        spread = np.sqrt((centred**2).sum(axis=1)) * np.sqrt(((v - v.mean()) ** 2).sum())
        if spread.min() <= 0:
            continue
        correlation = centred @ (v - v.mean()) / spread
        best = int(np.argmax(correlation))
        if correlation[best] < MIN_CORRELATION or best in (0, lags):
            continue
        gain = float(np.polyfit(lagged[best], v, 1)[0])
        rows.append({"start_s": float(grid[start]), "delay_s": best * GRID_S,
                     "correlation": float(correlation[best]), "gain": gain})
    return pd.DataFrame(rows, columns=["start_s", "delay_s", "correlation", "gain"])


def inhibited_runs(trial: RobotTrial, axis: int, threshold: float) -> tuple[float, np.ndarray]:
    """``(share of inhibited blocks, run lengths in blocks)`` of one trial under the label rule
    ``|Δp_axis| <= threshold`` (module doc)."""
    relative = relative_blocks(trial.p[:, [axis]], BLOCK_ROWS, (0,))
    inhibited = inhibited_blocks(relative, 0, threshold)
    lengths = np.array([end - start for start, end in _runs(inhibited, 1)], dtype=np.int64)
    return float(inhibited.mean()), lengths


def inhibition_summary(trials: Sequence[RobotTrial], axis: int,
                       threshold: float) -> dict[str, float]:
    """Over every trial's blocks and runs: ``share`` of inhibited blocks, ``trial_share`` (the
    distribution of the trials' shares), the runs' ``median`` and ``p90`` length (blocks), and
    the share of ``single`` -block runs among ``runs``."""
    shares, lengths, blocks = [], [], 0
    for trial in trials:
        share, runs = inhibited_runs(trial, axis, threshold)
        n_blocks = len(trial.p) // BLOCK_ROWS - 1
        shares.append(share)
        lengths.append(runs)
        blocks += n_blocks
    runs = np.concatenate(lengths)
    inhibited = float(runs.sum())
    return {"share": inhibited / blocks, "trial_share": distribution(np.asarray(shares)),
            "runs": int(len(runs)), "median": float(np.median(runs)),
            "p90": float(np.percentile(runs, 90)), "single": float(np.mean(runs == 1))}


def spacing(stamp_s: np.ndarray) -> dict[str, float]:
    """One trial's row spacing from its ``(R,)`` stamps (s): ``spacing_s`` (median) and
    ``mean_spacing_s`` (s), ``short_spacing`` and ``long_spacing`` (the shares of the spacings
    below :data:`SHORT_SPACING_S` and above :data:`LONG_SPACING_S`) and ``block_cv`` (the
    standard deviation of the durations of its :data:`BLOCK_ROWS`-row blocks over their mean)."""
    spacings = np.diff(stamp_s)
    durations = np.diff(stamp_s[BLOCK_ROWS - 1::BLOCK_ROWS])
    return {"spacing_s": float(np.median(spacings)), "mean_spacing_s": float(spacings.mean()),
            "short_spacing": float(np.mean(spacings < SHORT_SPACING_S)),
            "long_spacing": float(np.mean(spacings > LONG_SPACING_S)),
            "block_cv": float(durations.std() / durations.mean())}


def robot_fits(trials: Sequence[RobotTrial]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per trial (``trial``, ``ka``, :func:`spacing`'s four, ``rest_blocks``, ``force_rest_<axis>``,
    ``position_rest_<axis>``, ``slope_<axis>``, ``windows``, ``delay_s``, ``gain``, ``ka_motion``,
    ``flagged``) and every counted window (``trial`` and :func:`delay_windows`' columns)."""
    rows, windows = [], []
    for trial in trials:
        n_rest, force, position = rest_noise(trial)
        slopes = motion_slopes(trial)
        found = delay_windows(trial.stamp_s, trial.p[:, Y],
                              trial.ka * (trial.f_s[:, Y] - trial.f_ref[:, Y]))
        found.insert(0, "trial", trial.trial_id)
        windows.append(found)
        gain = float(found["gain"].median()) if len(found) else np.nan
        row: dict[str, Any] = {"trial": trial.trial_id, "ka": trial.ka,
                               **spacing(trial.stamp_s), "rest_blocks": n_rest}
        for i, axis in enumerate(AXES):
            row[f"force_rest_{axis}"] = float(force[i])
            row[f"position_rest_{axis}"] = float(position[i])
            row[f"slope_{axis}"] = float(slopes[i])
        ka_motion = trial.ka * gain
        row.update(windows=len(found),
                   delay_s=float(found["delay_s"].median()) if len(found) else np.nan,
                   gain=gain, ka_motion=ka_motion,
                   flagged=bool(np.isfinite(gain) and not
                                1 / KA_FACTOR <= gain <= KA_FACTOR))
        rows.append(row)
    return pd.DataFrame(rows), pd.concat(windows, ignore_index=True)


def distribution(values: pd.Series | np.ndarray) -> dict[str, float]:
    """``median``, ``p25``, ``p75`` and ``n`` of the finite ``values``."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    if not len(finite):
        return {"median": np.nan, "p25": np.nan, "p75": np.nan, "n": 0}
    return {"median": float(np.median(finite)), "p25": float(np.percentile(finite, 25)),
            "p75": float(np.percentile(finite, 75)), "n": int(len(finite))}


def robot_summary(per_trial: pd.DataFrame, windows: pd.DataFrame) -> dict[str, Any]:
    """The distributions ``kinodyn calibrate`` prints: per axis over trials the rest noise and
    the motion slope, the trials' row spacing, over counted windows the delay and (flagged
    trials left out) the gain, and the flagged trials."""
    summary: dict[str, Any] = {"trials": int(len(per_trial))}
    for name in ("force_rest", "position_rest", "slope"):
        summary[name] = {axis: distribution(per_trial[f"{name}_{axis}"]) for axis in AXES}
    summary["spacing_s"] = {**distribution(per_trial["spacing_s"]),
                            "min": float(per_trial["spacing_s"].min()),
                            "max": float(per_trial["spacing_s"].max())}
    for name in ("mean_spacing_s", "short_spacing", "long_spacing", "block_cv"):
        summary[name] = distribution(per_trial[name])
    flagged = per_trial.loc[per_trial["flagged"], "trial"].tolist()
    summary["delay_s"] = {**distribution(windows["delay_s"]),
                          "trials": int(windows["trial"].nunique())}
    kept = windows[~windows["trial"].isin(flagged)]
    summary["gain"] = {**distribution(kept["gain"]), "trials": int(kept["trial"].nunique())}
    summary["flagged"] = per_trial.loc[per_trial["flagged"],
                                       ["trial", "ka", "ka_motion", "gain"]].to_dict("records")
    return summary
