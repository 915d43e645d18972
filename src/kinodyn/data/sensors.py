"""What the simulated robot's sensors add to the truth: force bias, drift and low-pass noise,
position noise, and the jitter of the files' timestamps.

The numbers come from the authors' real cutting trials, as fitted by ``python -m
kinodyn.tools.calibrate`` (:mod:`kinodyn.data.calibration`), except where marked chosen::

    f_s = f_true + b + d t + n_k          per trial and axis
    b   ~ N(0, 0.45^2) N                  bias: spread across real trials of the first rows' mean
    d   ~ N(0, (0.05 N / 20 s)^2)         slow drift, chosen (a strain-gauge sensor warming up)
    n_k = rho n_(k-1) + sqrt(1 - rho^2) sigma w_k,  w_k ~ N(0, 1)
          sigma = 0.038 N, rho = 0.36     the real residual noise around an 11-row moving
                                          average, and its lag-1 autocorrelation: white noise
                                          through a first-order low-pass (corner
                                          -ln(rho) / (2 pi dt) = 28 Hz at the real
                                          5.8 ms, 33 Hz at the simulated 5 ms)
    p_measured = p + N(0, (5e-6 m)^2)     chosen (below the real residual, which the arm's
                                          motion dominates)

Timestamps: the controller ticks every 5 ms; each row's ``field.header.stamp`` is its tick plus
a jitter ``U(-1, 1) ms`` (the same on the trial's files), so the spacing runs from 3 to 7 ms
around 5 ms like the real data's 5-95 % range (2.9-7.0 ms, median 5.8 ms pooled; per trial the
median is about 3 or 6 ms).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

DRIFT_N_PER_S = 0.05 / 20.0


def force_noise(rng: np.random.Generator, n_rows: int, sigma: float, rho: float,
                bias: float, drift_per_s: float, rate_hz: float) -> np.ndarray:
    """``(n_rows, 3)`` additive force error (N): bias + drift + AR(1) noise (module docstring).

    Draws, in order: the bias ``(3,)``, the drift ``(3,)``, the white noise ``(n_rows, 3)``, the
    noise's state before row 0 ``(1, 3)``.
    """
    offset = bias * rng.standard_normal(3)
    slope = drift_per_s * rng.standard_normal(3)
    white = rng.standard_normal((n_rows, 3))
    # the AR(1) recursion as a filter (scipy), started in its stationary state
    scale = sigma * np.sqrt(1.0 - rho * rho)
    before = sigma * rng.standard_normal((1, 3))  # the noise one row before row 0
    noise, _ = lfilter([scale], [1.0, -rho], white, axis=0, zi=rho * before)
    time = np.arange(n_rows)[:, None] / rate_hz
    return offset + slope * time + noise


def stamp_jitter_ns(rng: np.random.Generator, n_rows: int, jitter_s: float) -> np.ndarray:
    """``(n_rows,)`` int64 jitter of each row's stamp, ``U(-jitter_s, jitter_s)`` in ns."""
    limit = round(jitter_s * 1e9)
    if limit == 0:
        return np.zeros(n_rows, dtype=np.int64)
    return rng.integers(-limit, limit + 1, size=n_rows).astype(np.int64)
