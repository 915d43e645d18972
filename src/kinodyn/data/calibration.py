"""What the authors' real trials say about their robot, pooled per trial: the controller gain, the
response delay of the trials that move as commanded, the sample spacing and the force sensor's
noise around a moving average.

Run it as ``kinodyn calibrate [RAW_DIR] [DESCRIPTIONS]`` (default
``../shared/data/cutting_datasets`` and ``../shared/data/dataset_descriptions.csv``); it prints
every number below first. ``conf/config.yaml`` (``simulation``) records Kp and the force bias
from here; the rest of the pushing simulator's robot is fitted to the per-axis, windowed
estimators of :mod:`kinodyn.data.robot_fit`, which the tool prints next, for the real trials and
(``--against``) for the simulated files alike.

Controller gain. The real controller (paper Sec. III) writes ``f_ref`` with
``Ka f_ref = Kp (p - p_d) - dp_d/dt``; ``trajectory.txt`` holds the commanded sawing
position ``p_d`` on y (150 Hz, ``%time`` stamps), so on y::

    Ka f_ref,y + dp_d/dt = Kp (p_y - p_d) + c

is linear in ``Kp``. :func:`fit_gain` interpolates ``p_d`` at the position rows' ``%time``
(shifted by an offset scanned over +-50 ms in 2 ms steps), differentiates it on the stamps, and
fits ``Kp`` and ``c`` by least squares, keeping the offset of best R². A trial counts when its
R² >= 0.99 (one trial, 06_05/02, whose descriptions give Ka = 0.0001, does not fit: its Ka is
not the one its controller used).

Response delay. The commanded velocity of a row is ``u = Ka (f_s - f_ref)`` (y); the robot's
displacement should follow its integral. :func:`fit_delay` fits
``p_y(t) - p_y(0) = g U(t - d) + b`` with ``U`` the trapezoid integral of ``u`` over the stamps,
scanning the pure delay ``d`` from 0 to 300 ms in 2 ms steps (rows after the first 0.25 s). A
trial counts when the model holds: R² >= 0.99 and the gain ``g`` within 10 % of 1 (in the other
trials the knife is held by the material, and the robot moves less than it is commanded).

Sensor and clock. The force noise of a trial is the residual of each force axis around its
centred 11-row moving average (rows away from the ends): its standard deviation and its lag-1
autocorrelation ``rho`` (an AR(1) noise, i.e. white noise through a first-order low-pass of
corner ``-ln(rho) / (2 pi dt)``). The force bias is the spread across trials of each trial's
mean force over its first 20 rows (the tool not yet cutting). The sample spacing is the
difference of consecutive ``field.header.stamp`` of positions.txt.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from kinodyn.data.descriptions import read_descriptions
from kinodyn.data.ingest import read_topic
from kinodyn.errors import RawDataError

logger = logging.getLogger(__name__)

VECTOR = ("field.vector.x", "field.vector.y", "field.vector.z")
WRENCH = ("field.wrench.force.x", "field.wrench.force.y", "field.wrench.force.z")
GAIN_OFFSETS_S = np.arange(-0.05, 0.0501, 0.002)
DELAYS_S = np.arange(0.0, 0.3001, 0.002)
MIN_R2 = 0.99
GAIN_TOLERANCE = 0.10
SETTLE_S = 0.25
SMOOTH_ROWS = 11
BIAS_ROWS = 20
Y = 1


@dataclass(frozen=True)
class RealTrial:
    """One real trial: ``time_s`` ``(R,)`` (``%time`` of positions, from 0), ``stamp_s``
    ``(R,)`` (header stamps, from 0), ``p``, ``f_s``, ``f_ref`` ``(R, 3)`` (m, N, N), the
    commanded y trajectory ``trajectory`` ``(T, 2)`` (time s on the same clock as ``time_s``,
    p_d m) and ``ka`` (m/(s N))."""

    trial_id: str
    ka: float
    time_s: np.ndarray
    stamp_s: np.ndarray
    p: np.ndarray
    f_s: np.ndarray
    f_ref: np.ndarray
    trajectory: np.ndarray


def read_real_trial(folder: Path, trial_id: str, ka: float) -> RealTrial:
    """Read positions, forces, f_ref (:func:`kinodyn.data.ingest.read_topic`) and
    trajectory.txt (``%time,field.data``) of one real trial."""
    p = read_topic(folder / "positions.txt", trial_id, VECTOR)
    f = read_topic(folder / "forces.txt", trial_id, WRENCH)
    r = read_topic(folder / "f_ref.txt", trial_id, VECTOR)
    path = folder / "trajectory.txt"
    try:
        trajectory = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as error:
        raise RawDataError(trial_id, path.name, f"unreadable trajectory ({error})") from None
    origin = p.time_ns[0]
    times = np.column_stack([(trajectory[:, 0] - origin) * 1e-9, trajectory[:, 1]])
    return RealTrial(trial_id=trial_id, ka=float(ka), time_s=(p.time_ns - origin) * 1e-9,
                     stamp_s=(p.stamp_ns - p.stamp_ns[0]) * 1e-9, p=p.values, f_s=f.values,
                     f_ref=r.values, trajectory=times)


def _r2(target: np.ndarray, design: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares coefficients of ``target ~ design`` and the fit's R²."""
    coefficients, *_ = np.linalg.lstsq(design, target, rcond=None)
    residual = target - design @ coefficients
    return coefficients, float(1.0 - residual.var() / target.var())


def fit_gain(trial: RealTrial) -> tuple[float, float, float]:
    """``(Kp, R², offset_s)`` of ``Ka f_ref,y + dp_d/dt = Kp (p_y - p_d) + c`` (module doc)."""
    best = (math.nan, -math.inf, math.nan)
    for offset in GAIN_OFFSETS_S:
        p_d = np.interp(trial.time_s, trial.trajectory[:, 0] + offset, trial.trajectory[:, 1])
        v_d = np.gradient(p_d, trial.time_s)
        error = trial.p[:, Y] - p_d
        design = np.column_stack([error, np.ones_like(error)])
        target = trial.ka * trial.f_ref[:, Y] + v_d
        coefficients, _ = _r2(target, design)
        residual = target - design @ coefficients
        r2 = float(1.0 - residual.var() / (trial.ka * trial.f_ref[:, Y]).var())
        if r2 > best[1]:
            best = (float(coefficients[0]), r2, float(offset))
    return best


def fit_delay(stamp_s: np.ndarray, position: np.ndarray,
              command: np.ndarray) -> tuple[float, float, float]:
    """``(delay_s, gain, R²)`` of ``p(t) - p(0) = g U(t - d) + b`` (module docstring).

    ``stamp_s``, ``position`` (m) and ``command`` (m/s) are ``(R,)`` arrays of one axis.
    """
    integral = np.concatenate(
        [[0.0], np.cumsum((command[1:] + command[:-1]) / 2 * np.diff(stamp_s))])
    moved = position - position[0]
    keep = stamp_s > stamp_s[0] + SETTLE_S
    best = (math.nan, math.nan, -math.inf)
    for delay in DELAYS_S:
        shifted = np.interp(stamp_s - delay, stamp_s, integral)[keep]
        coefficients, r2 = _r2(moved[keep], np.column_stack([shifted, np.ones_like(shifted)]))
        if r2 > best[2]:
            best = (float(delay), float(coefficients[0]), r2)
    return best


def force_noise(f_s: np.ndarray) -> tuple[float, float]:
    """``(sigma_N, rho)``: residual std and lag-1 autocorrelation of ``(R, 3)`` forces around
    their centred moving average, pooled over the three axes."""
    kernel = np.ones(SMOOTH_ROWS) / SMOOTH_ROWS
    half = SMOOTH_ROWS // 2
    residuals = [f_s[:, axis] - np.convolve(f_s[:, axis], kernel, mode="same")
                 for axis in range(3)]
    inner = np.stack([r[half:-half] for r in residuals])  # (3, R - 2 half)
    inner = inner - inner.mean(axis=1, keepdims=True)
    rho = float((inner[:, 1:] * inner[:, :-1]).sum() / (inner * inner).sum())
    return float(inner.std()), rho


def real_trials(raw_dir: Path, descriptions: Path,
                objects: tuple[str, ...] = ("zucchini", "potato", "carrot")) -> list[RealTrial]:
    """Every described trial of ``raw_dir``'s ``train`` and ``test`` folders, in id order."""
    table = read_descriptions(descriptions, objects)
    ka = dict(zip(table["trial"], table["Ka"], strict=True))
    folders = sorted(p for split in ("train", "test") for p in (raw_dir / split).glob("*/*"))
    trials = []
    for folder in folders:
        trial_id = f"{folder.parent.name}/{folder.name}"
        if trial_id in ka and np.isfinite(ka[trial_id]):
            trials.append(read_real_trial(folder, trial_id, ka[trial_id]))
    return sorted(trials, key=lambda t: t.trial_id)


def calibrate(trials: list[RealTrial]) -> tuple[pd.DataFrame, dict[str, float]]:
    """Per-trial fits (one row per trial) and the summary the simulator is tuned to:
    ``kp`` (median of the accepted gain fits), ``kp_r2`` (their median R²), ``delay_s`` (median
    accepted delay), ``delay_r2``, the counts, ``spacing_median_s``, ``spacing_p05_s``,
    ``spacing_p95_s`` (pooled over trials), ``force_noise_n``, ``force_noise_rho`` (medians),
    ``force_bias_n`` (std across trials of the first rows' mean force, pooled over axes)."""
    rows = []
    for trial in trials:
        kp, kp_r2, offset = fit_gain(trial)
        command = trial.ka * (trial.f_s[:, Y] - trial.f_ref[:, Y])
        delay, gain, delay_r2 = fit_delay(trial.stamp_s, trial.p[:, Y], command)
        sigma, rho = force_noise(trial.f_s)
        rows.append({"trial": trial.trial_id, "ka": trial.ka, "kp": kp, "kp_r2": kp_r2,
                     "offset_s": offset, "delay_s": delay, "delay_gain": gain,
                     "delay_r2": delay_r2, "noise_n": sigma, "noise_rho": rho})
    table = pd.DataFrame(rows)
    gains = table[table["kp_r2"] >= MIN_R2]
    delays = table[(table["delay_r2"] >= MIN_R2)
                   & ((table["delay_gain"] - 1).abs() <= GAIN_TOLERANCE)]
    spacing = np.concatenate([np.diff(t.stamp_s) for t in trials])
    starts = np.stack([t.f_s[:BIAS_ROWS].mean(axis=0) for t in trials])  # (n, 3)
    summary = {
        "kp": float(gains["kp"].median()), "kp_r2": float(gains["kp_r2"].median()),
        "kp_trials": float(len(gains)), "trials": float(len(table)),
        "delay_s": float(delays["delay_s"].median()),
        "delay_r2": float(delays["delay_r2"].median()), "delay_trials": float(len(delays)),
        "spacing_median_s": float(np.median(spacing)),
        "spacing_p05_s": float(np.percentile(spacing, 5)),
        "spacing_p95_s": float(np.percentile(spacing, 95)),
        "force_noise_n": float(table["noise_n"].median()),
        "force_noise_rho": float(table["noise_rho"].median()),
        "force_bias_n": float(starts.std(axis=0, ddof=1).mean()),
    }
    return table, summary
