"""What the simulated robot's sensors add to the truth: force bias, drift and noise, position
noise, and the jitter of the files' timestamps.

The pushing dataset's sensors (:func:`power_law_force_error`) are fitted on the authors' real
cutting trials so that ``kinodyn calibrate --against pushing`` (:mod:`kinodyn.data.robot_fit`)
measures on the simulated files what it measures on the real ones, per axis (x, y, z)::

    f_s = f_true + b + d t + n            per trial and axis
    b   ~ N(0, 0.45^2) N                  bias: spread across real trials of the first rows' mean
    d   ~ N(0, (0.05 N / 20 s)^2)         slow drift, chosen (a strain-gauge sensor warming up)
    n   power-law noise                   its spectrum falls as f^slope above 5 Hz and rises as
                                          f^2 below; slope -1.7 / -1.75 / -2.35 and a std within a
                                          10-row block of 0.0119 / 0.0578 / 0.0119 N, so that the
                                          force in motion has the real slopes at 5-50 Hz
                                          (-1.90 / -1.94 / -2.55) and at rest the real block std
                                          (0.0106 / 0.0516 / 0.0106 N, medians)
    p_measured = p + N(0, sigma_p^2)      sigma_p = 0.25 / 0.30 / 0.45 um: with the arm's own
                                          motion at rest, the real 0.29 / 0.62 / 0.53 um

Below 5 Hz the noise is small on purpose: the sensor's slow error is its bias and drift, and a
noise that wandered there would move the admittance-controlled arm at rest far more than the
real one moves (the changes of a rest block's mean force to the next, 0.012 / 0.065 / 0.019 N
on the real trials, are what the simulated ones show).

The explanation benchmark's robot keeps the first simulator's sensor (:func:`force_noise`): the
same AR(1) noise on every axis, ``n_k = rho n_(k-1) + sqrt(1 - rho^2) sigma w_k`` with sigma =
0.038 N and rho = 0.36 (the real residual around an 11-row moving average and its lag-1
autocorrelation, pooled), and white position noise of 5 um.

Timestamps: each row's ``field.header.stamp`` is its controller tick
(:func:`kinodyn.data.simulator.controller_ticks`: on a 3 ms clock, a rate wandering within the
trial like the real robot's) plus a jitter ``U(-0.15, 0.15) ms`` (the same on the trial's
files), the real one-tick spacings' spread (3.005 +- 0.125 ms). The pushing dataset's force
noise is drawn at 1 kHz and read at the ticks (``sample_at``).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

DRIFT_N_PER_S = 0.05 / 20.0
#: The rows of a block over which the power-law noise's size is defined (the calibrate tool's).
BLOCK_ROWS = 10


def force_noise(rng: np.random.Generator, n_rows: int, sigma: np.ndarray, rho: float,
                bias: float, drift_per_s: float, rate_hz: float) -> np.ndarray:
    """``(n_rows, 3)`` additive force error (N): bias + drift + AR(1) noise of ``sigma`` ``(3,)``
    per axis (module docstring).

    Draws, in order: the bias ``(3,)``, the drift ``(3,)``, the white noise ``(n_rows, 3)``, the
    noise's state before row 0 ``(1, 3)``.
    """
    sigma = np.asarray(sigma, dtype=np.float64)
    offset = bias * rng.standard_normal(3)
    slope = drift_per_s * rng.standard_normal(3)
    white = rng.standard_normal((n_rows, 3))
    # the AR(1) recursion as a filter (scipy), started in its stationary state
    scale = sigma * np.sqrt(1.0 - rho * rho)
    before = sigma * rng.standard_normal((1, 3))  # the noise one row before row 0
    noise, _ = lfilter([1.0], [1.0, -rho], white * scale, axis=0, zi=rho * before)
    time = np.arange(n_rows)[:, None] / rate_hz
    return offset + slope * time + noise


def _block_residual_variance(covariance: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(3,)``: the expected variance, per axis, of a noise about its own straight line in time
    over blocks of :data:`BLOCK_ROWS` consecutive samples at ``times`` ``(R,)`` (in samples of
    the noise's grid), averaged over the blocks; ``covariance`` ``(L, 3)`` its autocovariance
    at lags ``0 .. L - 1``. For one block with covariance ``C`` it is ``trace(P C) / (M - 2)``,
    ``P`` the projection off a line in the block's times."""
    count = len(times) // BLOCK_ROWS
    blocks = np.asarray(times[:count * BLOCK_ROWS], dtype=np.int64).reshape(count, BLOCK_ROWS)
    lags = np.abs(blocks[:, :, None] - blocks[:, None, :])  # (B, M, M)
    centred = blocks - blocks.mean(axis=1, keepdims=True)
    unit = centred / np.linalg.norm(centred, axis=1, keepdims=True)
    off_line = (np.eye(BLOCK_ROWS)[None] - 1.0 / BLOCK_ROWS
                - unit[:, :, None] * unit[:, None, :])  # (B, M, M)
    traces = np.einsum("bij,bjia->ba", off_line, covariance[lags])
    return traces.mean(axis=0) / (BLOCK_ROWS - 2)


def power_law_noise(rng: np.random.Generator, n_rows: int, sigma: np.ndarray, slope: np.ndarray,
                    corner_hz: float, rate_hz: float,
                    sample_at: np.ndarray | None = None) -> np.ndarray:
    """``(n_rows, 3)`` noise whose power spectrum falls as ``f^slope`` per axis above
    ``corner_hz`` and rises as ``f^2`` below it (the sensor's slow error is its bias and drift),
    scaled so that its expected standard deviation, within a block of :data:`BLOCK_ROWS` rows
    about its own straight line in time, is ``sigma`` ``(3,)``: the statistic ``kinodyn
    calibrate`` measures at rest (:mod:`kinodyn.data.robot_fit`). With ``sample_at`` ``(R,)``
    (indices into the ``n_rows`` samples at ``rate_hz``, increasing) the noise is read at those
    samples only, ``(R, 3)``, and the blocks are ten of them: the rows of a controller that does
    not tick at the noise's rate.

    White noise ``(n_rows, 3)`` drawn from ``rng`` is shaped in the frequency domain (numpy's
    FFT) by the amplitude ``(f / corner)^(slope / 2)`` above the corner, ``f / corner`` below.
    The scale is exact, not fitted: the shaped noise's autocovariance is the inverse FFT of the
    squared amplitude, and the residual's expected variance is ``trace(R C) / (M - 2)`` with
    ``C`` its ``M x M`` covariance and ``R`` the projection off a line (with ``sample_at``, the
    mean of that over the sampled blocks).
    """
    sigma, slope = np.asarray(sigma, dtype=np.float64), np.asarray(slope, dtype=np.float64)
    white = rng.standard_normal((n_rows, 3))
    frequency = np.fft.rfftfreq(n_rows, 1.0 / rate_hz)
    ratio = (frequency / corner_hz)[:, None]
    amplitude = np.where(ratio >= 1.0, np.maximum(ratio, 1.0) ** (slope[None, :] / 2), ratio)
    shaped = np.fft.irfft(np.fft.rfft(white, axis=0) * amplitude, n=n_rows, axis=0)
    if sample_at is not None:
        at = np.asarray(sample_at, dtype=np.int64)
        covariance = np.fft.irfft(amplitude**2, n=n_rows, axis=0)
        return shaped[at] * (sigma / np.sqrt(_block_residual_variance(covariance, at)))
    covariance = np.fft.irfft(amplitude**2, n=n_rows, axis=0)[:BLOCK_ROWS]  # lags 0..M-1
    lags = np.abs(np.subtract.outer(np.arange(BLOCK_ROWS), np.arange(BLOCK_ROWS)))
    line = np.column_stack([np.ones(BLOCK_ROWS), np.arange(BLOCK_ROWS, dtype=np.float64)])
    off_line = np.eye(BLOCK_ROWS) - line @ np.linalg.pinv(line)
    residual = np.array([np.trace(off_line @ covariance[lags, axis]) for axis in range(3)])
    return shaped * (sigma / np.sqrt(residual / (BLOCK_ROWS - 2)))


def power_law_force_error(rng: np.random.Generator, n_rows: int, sigma: np.ndarray,
                          slope: np.ndarray, corner_hz: float, bias: float, drift_per_s: float,
                          rate_hz: float, sample_at: np.ndarray | None = None) -> np.ndarray:
    """``(n_rows, 3)`` additive force error (N): bias + drift + :func:`power_law_noise` (with
    ``sample_at``, ``(R, 3)`` at those samples).

    Draws, in order: the bias ``(3,)``, the drift ``(3,)``, the noise's white noise."""
    offset = bias * rng.standard_normal(3)
    drift = drift_per_s * rng.standard_normal(3)
    noise = power_law_noise(rng, n_rows, sigma, slope, corner_hz, rate_hz, sample_at)
    at = np.arange(n_rows) if sample_at is None else np.asarray(sample_at, dtype=np.int64)
    return offset + drift * (at[:, None] / rate_hz) + noise


def stamp_jitter_ns(rng: np.random.Generator, n_rows: int, jitter_s: float) -> np.ndarray:
    """``(n_rows,)`` int64 jitter of each row's stamp, ``U(-jitter_s, jitter_s)`` in ns."""
    limit = round(jitter_s * 1e9)
    if limit == 0:
        return np.zeros(n_rows, dtype=np.int64)
    return rng.integers(-limit, limit + 1, size=n_rows).astype(np.int64)
