"""The simulated sensors (kinodyn.data.sensors): the power-law force noise is the size and the
spectrum it says, and the first simulator's AR(1) noise is what it always was."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter, welch

from kinodyn.data.sensors import BLOCK_ROWS, force_noise, power_law_noise

RATE_HZ = 200.0


def block_residual_variance(noise: np.ndarray) -> np.ndarray:
    """Per column, the mean over whole 10-row blocks of the residual variance (ddof 2) about
    each block's own line."""
    blocks = noise[: len(noise) // BLOCK_ROWS * BLOCK_ROWS].reshape(-1, BLOCK_ROWS, 3)
    t = np.arange(BLOCK_ROWS) - (BLOCK_ROWS - 1) / 2
    centred = blocks - blocks.mean(axis=1, keepdims=True)
    slope = np.einsum("r,nrk->nk", t, centred) / (t**2).sum()
    residual = centred - slope[:, None, :] * t[None, :, None]
    return ((residual**2).sum(axis=1) / (BLOCK_ROWS - 2)).mean(axis=0)


def test_the_power_law_noise_has_its_block_std_and_its_slope() -> None:
    sigma, slope = np.array([0.01, 0.05, 0.02]), np.array([-1.0, -2.0, 0.0])
    noise = power_law_noise(np.random.default_rng(0), 400_000, sigma, slope, 5.0, RATE_HZ)
    # the scale is the expectation, so 40,000 blocks average to it within 1 %
    np.testing.assert_allclose(np.sqrt(block_residual_variance(noise)), sigma, rtol=0.01)
    frequency, power = welch(noise, fs=RATE_HZ, nperseg=1024, axis=0)
    above = (frequency >= 10) & (frequency <= 90)
    for axis in range(3):
        fitted = np.polyfit(np.log(frequency[above]), np.log(power[above, axis]), 1)[0]
        assert fitted == pytest.approx(slope[axis], abs=0.05), axis
    # below the corner the power rises as f^2: at 1 Hz a twenty-fifth of its 5 Hz level
    at = [np.argmin(np.abs(frequency - f)) for f in (1.0, 5.0)]
    ratio = power[at[0]] / power[at[1]]
    assert np.all((ratio > (1 / 25) / 1.5) & (ratio < (1 / 25) * 1.5)), ratio


def test_the_ar1_noise_is_the_first_simulators_filter() -> None:
    # the per-axis sigma gives the bits the scalar one gave: lfilter([scale]) on white noise
    sigma, rho = 0.038, 0.36
    found = force_noise(np.random.default_rng(7), 500, np.full(3, sigma), rho, 0.45, 0.0025,
                        RATE_HZ)
    rng = np.random.default_rng(7)
    offset, slope = 0.45 * rng.standard_normal(3), 0.0025 * rng.standard_normal(3)
    white = rng.standard_normal((500, 3))
    before = sigma * rng.standard_normal((1, 3))
    noise, _ = lfilter([sigma * np.sqrt(1 - rho * rho)], [1.0, -rho], white, axis=0,
                       zi=rho * before)
    expected = offset + slope * (np.arange(500)[:, None] / RATE_HZ) + noise
    assert np.array_equal(found, expected)
