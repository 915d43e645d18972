"""The calibration of the simulated robot on the authors' real trials (kinodyn.data.calibration)
and what the simulator does with it: Kp, the command-to-velocity delay, the recorded config."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import PROJECT_ROOT

from kinodyn.data import simulator as sim
from kinodyn.data.calibration import RealTrial, calibrate, fit_delay, fit_gain, real_trials
from kinodyn.tools.calibrate import summary_lines

SIMULATION = yaml.safe_load((PROJECT_ROOT / "conf" / "config.yaml").read_text())["simulation"]


def synthetic_trial(kp: float, ka: float) -> RealTrial:
    """A trial whose f_ref obeys Ka f_ref = Kp (p - p_d) - dp_d/dt exactly, on jittered stamps."""
    rng = np.random.default_rng(0)
    stamps = np.cumsum(rng.uniform(0.003, 0.007, 800))
    stamps -= stamps[0]
    trajectory_t = np.arange(0, 4.2, 1 / 150)
    trajectory = np.column_stack([trajectory_t, -0.2 + 0.02 * (1 - np.cos(np.pi * trajectory_t))])
    p_d = np.interp(stamps, trajectory[:, 0], trajectory[:, 1])
    v_d = np.gradient(p_d, stamps)
    p = np.zeros((800, 3))
    p[:, 1] = p_d + 0.003 * np.sin(5 * stamps)
    f_ref = np.zeros((800, 3))
    f_ref[:, 1] = (kp * (p[:, 1] - p_d) - v_d) / ka
    return RealTrial(trial_id="x/01", ka=ka, time_s=stamps, stamp_s=stamps, p=p,
                     f_s=np.zeros((800, 3)), f_ref=f_ref, trajectory=trajectory)


def test_the_gain_fit_recovers_a_known_kp() -> None:
    kp, r2, offset = fit_gain(synthetic_trial(1.7, 0.005))
    assert kp == pytest.approx(1.7, rel=1e-9) and r2 == pytest.approx(1.0, abs=1e-12)
    assert abs(offset) < 1e-9


def test_the_delay_fit_recovers_a_known_delay() -> None:
    # the position follows the integral of the command 40 ms late, at unit gain
    stamps = np.arange(2000) * 0.005
    command = 0.01 * np.sin(2 * np.pi * 0.4 * stamps) + 0.004 * np.sin(2 * np.pi * 1.3 * stamps)
    integral = np.concatenate([[0.0], np.cumsum((command[1:] + command[:-1]) / 2 * 0.005)])
    position = 0.3 + np.interp(stamps - 0.040, stamps, integral)
    delay, gain, r2 = fit_delay(stamps, position, command)
    assert delay == pytest.approx(0.040, abs=1e-9)
    assert gain == pytest.approx(1.0, abs=1e-9) and r2 > 0.999999


@pytest.fixture(scope="module")
def summary(real_data: Path) -> dict[str, float]:
    trials = real_trials(real_data / "cutting_datasets", real_data / "dataset_descriptions.csv")
    return calibrate(trials)[1]


def test_the_real_robot_has_kp_one_and_a_62_ms_delay(summary: dict[str, float]) -> None:
    assert summary["trials"] == 43  # 44 trials, 12_05/25 undescribed
    assert summary["kp_trials"] == 42  # all but 06_05/02 (its Ka of 0.0001 is not its own)
    assert summary["kp"] == pytest.approx(1.0, abs=0.005) and summary["kp_r2"] > 0.9999
    assert summary["delay_trials"] == 6 and summary["delay_r2"] > 0.999
    assert summary["delay_s"] == pytest.approx(0.062, abs=1e-9)  # a 2 ms grid
    assert 0.0025 < summary["spacing_p05_s"] < 0.0035 < 0.0065 < summary["spacing_p95_s"]
    lines = summary_lines(summary)
    assert lines[0].startswith("Kp = 0.99") and "42/43 trials" in lines[0]
    assert lines[1].startswith("command-to-velocity delay = 62 ms")


def test_the_config_records_the_calibration(summary: dict[str, float]) -> None:
    assert SIMULATION["kp"] == round(summary["kp"], 2)
    assert SIMULATION["force_bias_n"] == round(summary["force_bias_n"], 2)
    # the library's defaults are the recorded values (the per-axis ones as lists in YAML)
    defaults = sim.PushParams()
    for key in ("kp", "command_delay_s", "velocity_lag_s", "tracking_damping",
                "viscous_friction", "force_noise_n", "force_noise_slope", "position_noise_m",
                "force_bias_n"):
        value = getattr(defaults, key)
        assert (list(value) if isinstance(value, tuple) else value) == SIMULATION[key], key
    # the explanation benchmark's robot is the first simulator's, whatever the dataset's
    first = sim.SHORT_REST_ROBOT
    assert (first.command_delay_s, first.velocity_lag_s, first.tracking_damping) == (
        0.04, 0.02, 0.0)
    assert first.force_noise_slope is None and first.force_noise_n == (0.038,) * 3


